// The shooting solver's fresh links (solver/shooting_solver.h): their
// transfers from the cache, from their reverses in the same batch, from the
// last shot's log (solver/transfer_pages.h), or evaluated, in parallel.
#include <algorithm>
#include <atomic>

#include "solver/link_cost.h"
#include "util/check.h"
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
  std::vector<std::pair<uint32_t, uint32_t>>& mirrored = scratch_mirrored_;  // (link, place in todo of its reverse)
  BatchPairs& batch = scratch_batch_;                                       // pair key -> place in todo
  todo.clear(), mirrored.clear();
  batch.Reset(fresh.size());
  auto pair_key = [](uint64_t r, uint64_t e) { return r * 0x9E3779B97F4A7C15ull ^ (e + 0x632BE59BD9B4E019ull); };
  // Reciprocity: A'_r K_re = A'_e K_er, visibility shared (a deferred one
  // is found with the reverse's rays).
  auto reverse_of = [&](uint32_t id, const CachedTransfer& t) {
    HierLink& l = links_[id];
    emitter_seen_[id] = t.receiver_seen;  // the reverse's receiver is this link's emitter
    l.unoccluded = ReverseCoefficient(hierarchy_, t.unoccluded, l.emitter, l.receiver);
    l.visibility = !Deferred(t.visibility) ? t.visibility
                   : t.visibility == kDeferredReversed ? TransferEvaluator::kDeferredVisibility
                                                       : kDeferredReversed;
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
  // What decides whether a fresh link's rays are needed now: the power it
  // would carry and its threshold (Decide()'s), found by Expand.
  const std::vector<std::pair<double, double>>& power = fresh_power_;
  HRAD_CHECK(power.size() == fresh.size());
  // A link that will be refined (WantsRefinement) gets its coefficient from
  // its children: its own rays would go unused. Its visibility stays
  // deferred until a decision needs it (an end that cannot split).
  auto needs_visibility = [&](size_t f) {
    return !WantsRefinement(links_[fresh[f]], power[f].first, power[f].second);
  };
  std::vector<uint32_t>& resolve = scratch_resolve_;  // fresh places found with a deferred visibility they need
  resolve.clear();
  for (size_t f = 0; f < fresh.size(); ++f) {
    const uint32_t id = fresh[f];
    HierLink& l = links_[id];
    const auto [kr, ke] = keys[f];
    if (auto same = cache_.Find(kr, ke)) {
      l.unoccluded = same->unoccluded;
      l.visibility = same->visibility;
      l.set_must_refine(same->must_refine);
      l.set_overlap_measured(same->overlap_measured);
      emitter_seen_[id] = same->emitter_seen;
      cost_[id] = EncodeCost(same->cost);
      if (Deferred(l.visibility) && needs_visibility(f)) resolve.push_back(static_cast<uint32_t>(f));
    } else if (auto c = cache_.Find(ke, kr)) {
      reverse_of(id, *c);
      cost_[id] = EncodeCost(c->cost);
      if (Deferred(l.visibility) && needs_visibility(f)) resolve.push_back(static_cast<uint32_t>(f));
    } else if (const auto other = batch.Find(pair_key(ke, kr))) {
      mirrored.push_back({id, *other});
    } else {
      batch.Insert(pair_key(kr, ke), static_cast<uint32_t>(todo.size()));
      todo.push_back(static_cast<uint32_t>(f));
    }
  }
  // A todo link's rays are cast if it or the link mirroring it needs them:
  // per todo link, the mirror's place in `fresh` (kNoMirror: none).
  constexpr uint32_t kNoMirror = ~0u;
  std::vector<uint32_t>& mirror = scratch_mirror_;
  mirror.assign(todo.size(), kNoMirror);
  for (size_t f = 0, m = 0; f < fresh.size() && m < mirrored.size(); ++f)
    if (fresh[f] == mirrored[m].first) mirror[mirrored[m++].second] = static_cast<uint32_t>(f);
  std::atomic<uint64_t> rays{0};
  std::vector<uint32_t>& cost = scratch_cost_;
  cost.resize(todo.size());
  // Per todo link, the samples its rays saw at its receiver (its emitter's
  // are emitter_seen_'s): for its mirror and the cache.
  std::vector<uint8_t>& receiver_seen = scratch_receiver_seen_;
  receiver_seen.assign(todo.size(), 0);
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
      receiver_seen[i] = t->receiver_seen;
      emitter_seen_[fresh[todo[i]]] = t->emitter_seen;
      cost[i] = t->cost;
      found[i] = 1;
    }
  }
  const uint32_t deferred_ray_cost = kRayCost * static_cast<uint32_t>(std::max(options_.visibility_samples, 0));
  auto body = [&](size_t begin, size_t end) {
    uint64_t local = 0;
    for (size_t i = begin; i < end; ++i) {
      if (i >= todo.size()) {  // a cache hit whose deferred visibility is needed
        uint32_t n = 0;
        ResolveVisibility(fresh[resolve[i - todo.size()]], &n);
        local += n;
        continue;
      }
      const uint32_t id = fresh[todo[i]];
      HierLink& l = links_[id];
      if (found.empty() || !found[i]) {
        const Transfer t = options_.defer_visibility ? transfer_.EvaluateDeferringVisibility(l.receiver, l.emitter)
                                                     : transfer_.Evaluate(l.receiver, l.emitter);
        l.unoccluded = t.unoccluded;
        l.visibility = t.visibility;
        l.set_must_refine(t.must_refine);
        receiver_seen[i] = t.receiver_seen;
        emitter_seen_[id] = t.emitter_seen;
        // The cost recorded is the evaluation's with its rays, cast or not:
        // what making it again would cost (the cache keeps the dearer).
        cost[i] = t.kernel_evaluations + kRayCost * t.rays + (Deferred(t.visibility) ? deferred_ray_cost : 0);
        local += t.rays;
      }
      if (!Deferred(l.visibility)) continue;
      bool need = !WantsRefinement(l, power[todo[i]].first, power[todo[i]].second);
      if (!need && mirror[i] != kNoMirror) {
        // Its mirror copies its visibility: the mirror's need is its own.
        HierLink m;
        m.receiver = l.emitter, m.emitter = l.receiver;
        m.unoccluded = ReverseCoefficient(hierarchy_, l.unoccluded, m.emitter, m.receiver);
        m.set_must_refine(l.must_refine());
        need = !WantsRefinement(m, power[mirror[i]].first, power[mirror[i]].second);
      }
      if (need) {
        uint32_t n = 0;
        receiver_seen[i] = ResolveVisibility(id, &n).receiver;
        local += n;
      }
    }
    rays += local;
  };
  // Small batches (the four children of one link) are not worth a hand-off.
  const size_t items = todo.size() + resolve.size();
  if (items < 8) {
    body(0, items);
  } else {
    pool_->ParallelFor(items, 2, body);
  }
  for (const auto& [id, other] : mirrored) {
    const uint32_t o_id = fresh[todo[other]];
    const HierLink& o = links_[o_id];
    reverse_of(id, {o.unoccluded, o.visibility, o.must_refine(), o.overlap_measured(), receiver_seen[other],
                    emitter_seen_[o_id]});
  }
  for (size_t i = 0; i < todo.size(); ++i) {
    const uint32_t id = fresh[todo[i]];
    cost_[id] = EncodeCost(cost[i]);
    const HierLink& l = links_[id];
    const auto [kr, ke] = keys[todo[i]];
    cache_.Store(kr, ke, {l.unoccluded, l.visibility, l.must_refine(), false, receiver_seen[i], emitter_seen_[id]},
                 cost[i]);
    // Only a transfer as its evaluation gives it is logged: one from the
    // cache may be its reverse's, or a measured overlap's, which differ in
    // their last bits from the evaluation that a shot without the log makes.
    if (paging)
      pages_->Record({kr, ke, l.unoccluded, l.visibility, cost[i], static_cast<uint8_t>(l.must_refine() ? 1 : 0),
                      receiver_seen[i], emitter_seen_[id]});
  }
  rays_ += rays.load();
  fresh.clear();
  fresh_power_.clear();
}

}  // namespace hrad
