// Cluster simplification for a view (the paper's section 5.3): which
// clusters become volumetric point elements, and what they show.
#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>

#include "solver/shooting_solver.h"

namespace hrad {

double ShootingSolver::ProjectedPixels(uint32_t c) const {
  const Camera& view = *options_.simplify_view;
  const NodeId node = NodeId::Cluster(c);
  const double r = static_cast<double>(hierarchy_.Radius(node));
  const double d = static_cast<double>(glm::length(hierarchy_.Center(node) - view.eye));
  if (d <= r) return std::numeric_limits<double>::infinity();  // the eye is inside
  // The bounding sphere's disk on the image: radius f tan(asin(r / d)).
  const double f = options_.simplify_height / (2.0 * std::tan(0.5 * static_cast<double>(view.yfov)));
  const double radius = f * r / std::sqrt(d * d - r * r);
  return M_PI * radius * radius;
}

template <typename OnCluster, typename OnPolygon>
void ShootingSolver::WalkCluster(uint32_t c, OnCluster on_cluster, OnPolygon on_polygon) const {
  std::vector<uint32_t> stack{c};
  while (!stack.empty()) {
    const uint32_t x = stack.back();
    stack.pop_back();
    on_cluster(x);
    for (NodeId k : hierarchy_.children(hierarchy_.cluster(x))) {
      if (k.is_cluster()) {
        stack.push_back(k.index());
      } else {
        on_polygon(hierarchy_.element(k.index()).polygon);
      }
    }
  }
}

void ShootingSolver::SimplifyClusters() {
  const size_t nc = hierarchy_.cluster_count();
  std::vector<uint8_t> emits(nc, 0);
  for (size_t i = nc; i-- > 0;) {  // pre-order ids: children after their parent
    for (NodeId k : hierarchy_.children(hierarchy_.cluster(static_cast<uint32_t>(i))))
      if (k.is_cluster() ? emits[k.index()] != 0 : IsSource(k)) emits[i] = 1;
  }
  // The largest small clusters, top down. Every cluster inside one is
  // marked too (a stored link may name an inner cluster); only the
  // outermost is shot as an element.
  std::vector<uint32_t> stack{0};
  while (!stack.empty()) {
    const uint32_t c = stack.back();
    stack.pop_back();
    if (c != 0 && !emits[c] && ProjectedPixels(c) < options_.simplify_pixels) {
      outermost_simplified_.push_back(c);
      WalkCluster(c, [&](uint32_t x) { simplified_[x] = 1; }, [&](uint32_t) { ++simplified_polygons_; });
      continue;
    }
    for (NodeId k : hierarchy_.children(hierarchy_.cluster(c)))
      if (k.is_cluster()) stack.push_back(k.index());
  }
  // Every stored link that names a node inside a simplified cluster lies
  // below a link splitting that cluster (as receiver, as emitter, or its
  // self-link): those lose their children, which are made again at the
  // cluster when next refined.
  std::vector<uint32_t> links{root_link_};
  while (!links.empty()) {
    const uint32_t id = links.back();
    links.pop_back();
    const HierLink& l = links_[id];
    if (l.first_child == kNoLink) continue;
    const Step split = StoredSplit(l, Step::kGather);
    const NodeId end = split == Step::kSplitEmitter ? l.emitter : l.receiver;
    if (end.is_cluster() && IsSimplified(end.index())) {
      FreeChildren(id);
      continue;
    }
    for (uint32_t c = l.first_child; c != kNoLink; c = links_[c].next_sibling()) links.push_back(c);
  }
  // Their contents go (no link refers to them now): subdivisions and
  // textures below the polygons.
  for (uint32_t c : outermost_simplified_) {
    WalkCluster(c, [](uint32_t) {}, [&](uint32_t p) {
      if (!hierarchy_.IsLeaf(p)) hierarchy_.Collapse(p);
      textures_.Prune(RadiosityTextures::Root(p));
    });
  }
}

void ShootingSolver::SimplifiedOutput(std::vector<SimplifiedCluster>& clusters,
                                      std::vector<uint32_t>& polygon_cluster) const {
  clusters.clear();
  polygon_cluster.assign(scene_.polygon_count(), kNoChild);
  for (uint32_t c : outermost_simplified_) {
    const auto index = static_cast<uint32_t>(clusters.size());
    const ClusterNode& cl = hierarchy_.cluster(c);
    clusters.push_back({cl.lo, cl.hi, cluster_b_[c], hierarchy_.Reflectance(NodeId::Cluster(c))});
    WalkCluster(c, [](uint32_t) {}, [&](uint32_t p) { polygon_cluster[p] = index; });
  }
}

}  // namespace hrad
