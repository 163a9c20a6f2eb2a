// The shooting solver's fresh links (solver/shooting_solver.h): their
// transfers from the cache, from their reverses in the same batch, from the
// last shot's log (solver/transfer_pages.h), or evaluated, in parallel.
#include <algorithm>
#include <atomic>

#include "solver/link_cost.h"
#include "solver/shooting_solver.h"

namespace hrad {

uint64_t ShootingSolver::NodeKey(NodeId n) const {
  return n.is_cluster() ? static_cast<uint64_t>(n.raw()) : hierarchy_.PlaceKey(n.index());
}

void ShootingSolver::EvaluateFresh(std::vector<uint32_t>& fresh) {
  if (fresh.empty()) return;
  // The cache first: the same link evaluated before and not stored (below
  // the cut-off, or from a source), or the other direction (reciprocity);
  // then the other direction in this batch (a self-link's split makes both
  // directions of every pair of children at once).
  // Scratch kept across calls (this runs once per round of every node).
  std::vector<uint32_t>& todo = scratch_todo_;  // the links to evaluate, as places in `fresh` (and `keys`)
  std::vector<std::pair<uint32_t, uint32_t>>& mirrored = scratch_mirrored_;  // (link, the link it reverses)
  BatchPairs& batch = scratch_batch_;                                       // pair key -> link, for the batch
  todo.clear(), mirrored.clear();
  batch.Reset(fresh.size());
  auto pair_key = [](uint64_t r, uint64_t e) { return r * 0x9E3779B97F4A7C15ull ^ (e + 0x632BE59BD9B4E019ull); };
  // Reciprocity: A'_r K_re = A'_e K_er, visibility shared.
  auto reverse_of = [&](HierLink& l, const CachedTransfer& t) {
    l.unoccluded = ReverseCoefficient(hierarchy_, t.unoccluded, l.emitter, l.receiver);
    l.visibility = t.visibility;
    l.set_must_refine(t.must_refine);
    l.set_overlap_measured(t.overlap_measured);
  };
  const bool paging = pages_ != nullptr && pages_->enabled();
  std::vector<std::pair<uint64_t, uint64_t>>& keys = scratch_keys_;  // per fresh link, (receiver, emitter)
  keys.resize(fresh.size());
  for (size_t f = 0; f < fresh.size(); ++f) {
    const HierLink& l = links_[fresh[f]];
    keys[f] = {NodeKey(l.receiver), NodeKey(l.emitter)};
    cache_.Prefetch(keys[f].first, keys[f].second);
    cache_.Prefetch(keys[f].second, keys[f].first);
  }
  for (size_t f = 0; f < fresh.size(); ++f) {
    const uint32_t id = fresh[f];
    HierLink& l = links_[id];
    const auto [kr, ke] = keys[f];
    if (auto same = cache_.Find(kr, ke)) {
      l.unoccluded = same->unoccluded;
      l.visibility = same->visibility;
      l.set_must_refine(same->must_refine);
      l.set_overlap_measured(same->overlap_measured);
      cost_[id] = EncodeCost(same->cost);
    } else if (auto c = cache_.Find(ke, kr)) {
      reverse_of(l, *c);
      cost_[id] = EncodeCost(c->cost);
    } else if (const auto other = batch.Find(pair_key(ke, kr))) {
      mirrored.push_back({id, *other});
    } else {
      batch.Insert(pair_key(kr, ke), id);
      todo.push_back(static_cast<uint32_t>(f));
    }
  }
  std::atomic<uint64_t> rays{0};
  std::vector<uint32_t>& cost = scratch_cost_;
  cost.resize(todo.size());
  // Branches out of core: a transfer read back is the one its evaluation
  // would give (the same values, the same cost recorded), without the rays.
  std::vector<uint8_t>& found = scratch_found_;
  found.assign(paging ? todo.size() : 0, 0);
  if (paging) {
    for (size_t i = 0; i < todo.size(); ++i) {
      HierLink& l = links_[fresh[todo[i]]];
      const PagedTransfer* t = pages_->Find(keys[todo[i]].first, keys[todo[i]].second);
      if (!t) continue;
      l.unoccluded = t->unoccluded;
      l.visibility = t->visibility;
      l.set_must_refine(t->must_refine != 0);
      cost[i] = t->cost;
      found[i] = 1;
    }
  }
  auto body = [&](size_t begin, size_t end) {
    uint64_t local = 0;
    for (size_t i = begin; i < end; ++i) {
      if (!found.empty() && found[i]) continue;
      HierLink& l = links_[fresh[todo[i]]];
      const Transfer t = transfer_.Evaluate(l.receiver, l.emitter);
      l.unoccluded = t.unoccluded;
      l.visibility = t.visibility;
      l.set_must_refine(t.must_refine);
      local += t.rays;
      cost[i] = t.kernel_evaluations + kRayCost * t.rays;
    }
    rays += local;
  };
  // Small batches (the four children of one link) are not worth a hand-off.
  if (todo.size() < 8) {
    body(0, todo.size());
  } else {
    pool_->ParallelFor(todo.size(), 2, body);
  }
  for (const auto& [id, other] : mirrored) {
    const HierLink& o = links_[other];
    reverse_of(links_[id], {o.unoccluded, o.visibility, o.must_refine(), o.overlap_measured()});
  }
  for (size_t i = 0; i < todo.size(); ++i) {
    const uint32_t id = fresh[todo[i]];
    cost_[id] = EncodeCost(cost[i]);
    const HierLink& l = links_[id];
    const auto [kr, ke] = keys[todo[i]];
    cache_.Store(kr, ke, {l.unoccluded, l.visibility, l.must_refine()}, cost[i]);
    // Only a transfer as its evaluation gives it is logged: one from the
    // cache may be its reverse's, or a measured overlap's, which differ in
    // their last bits from the evaluation that a shot without the log makes.
    if (paging)
      pages_->Record({kr, ke, l.unoccluded, l.visibility, cost[i], static_cast<uint8_t>(l.must_refine() ? 1 : 0)});
  }
  rays_ += rays.load();
  fresh.clear();
}

}  // namespace hrad
