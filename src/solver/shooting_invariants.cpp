// The link hierarchy's invariants (ShootingSolver::CheckLinkHierarchy),
// for tests and for checkpoints read back.
#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>

#include "solver/shooting_solver.h"

namespace hrad {

std::string ShootingSolver::CheckLinkHierarchy() const {
  std::vector<uint8_t> seen(links_.slot_count(), 0);
  std::vector<uint32_t> refs(refs_.size(), 0);
  std::vector<uint32_t> stack{root_link_};
  size_t reached = 0;
  auto node_ok = [&](NodeId n) {
    return n.is_cluster() ? n.index() < hierarchy_.cluster_count() : n.index() < hierarchy_.element_count();
  };
  // What simplification removed: clusters inside a simplified one, and the
  // polygons (with their elements) of any simplified cluster.
  std::vector<uint8_t> inside_cluster(hierarchy_.cluster_count(), 0), inside_polygon(scene_.polygon_count(), 0);
  for (uint32_t c = 0; c < hierarchy_.cluster_count(); ++c) {
    if (!IsSimplified(c)) continue;
    for (NodeId k : hierarchy_.children(hierarchy_.cluster(c))) {
      if (k.is_cluster()) {
        inside_cluster[k.index()] = 1;
      } else {
        inside_polygon[k.index()] = 1;
      }
    }
  }
  auto removed = [&](NodeId n) {
    return n.is_cluster() ? inside_cluster[n.index()] != 0 : inside_polygon[hierarchy_.element(n.index()).polygon] != 0;
  };
  while (!stack.empty()) {
    const uint32_t id = stack.back();
    stack.pop_back();
    if (id >= links_.slot_count() || links_.is_free(id)) return "link " + std::to_string(id) + " is free but named";
    if (seen[id]++) return "link " + std::to_string(id) + " is reached twice";
    ++reached;
    const HierLink& l = links_[id];
    if (!node_ok(l.receiver) || !node_ok(l.emitter)) return "link " + std::to_string(id) + " names no node";
    if (removed(l.receiver) || removed(l.emitter))
      return "link " + std::to_string(id) + " names a node inside a simplified cluster";
    if (iteration_ >= 1 && id != root_link_ && IsSource(l.emitter))
      return "link " + std::to_string(id) + " from a source is stored";
    auto count = [&](NodeId n) {
      if (!n.is_cluster() && n.index() >= polygons_) ++refs[n.index() - polygons_];
    };
    count(l.receiver);
    if (l.emitter != l.receiver) count(l.emitter);
    for (uint32_t c = l.first_child; c != kNoLink; c = links_[c].next_sibling()) {
      if (c >= links_.slot_count() || links_.is_free(c)) return "link " + std::to_string(id) + " has a freed child";
      const HierLink& k = links_[c];
      // A child splits one end of its parent (both for a self-link).
      auto child_of = [&](NodeId child, NodeId parent) {
        if (parent.is_cluster()) {
          for (NodeId x : hierarchy_.children(hierarchy_.cluster(parent.index())))
            if (x == child) return true;
          return false;
        }
        const uint32_t f = hierarchy_.element(parent.index()).first_child;
        return !child.is_cluster() && f != kNoChild && child.index() >= f && child.index() < f + 4;
      };
      const bool ok = l.is_self() ? child_of(k.receiver, l.receiver) && child_of(k.emitter, l.emitter)
                                  : (k.receiver == l.receiver && child_of(k.emitter, l.emitter)) ||
                                        (k.emitter == l.emitter && child_of(k.receiver, l.receiver));
      if (!ok) return "link " + std::to_string(c) + " does not split an end of its parent " + std::to_string(id);
      stack.push_back(c);
    }
  }
  if (reached != links_.live())
    return std::to_string(links_.live() - reached) + " live links are not reachable from the root";
  for (size_t e = 0; e < refs.size(); ++e)
    if (refs[e] != refs_[e]) return "element " + std::to_string(e + polygons_) + " reference count is wrong";
  return "";
}

}  // namespace hrad
