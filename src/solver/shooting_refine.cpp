// The shooting solver's refinement oracle (solver/shooting_solver.h): the
// BFA threshold of a link, at any scale, and what refinement does with it.
#include <algorithm>

#include "solver/shooting_solver.h"
#include "solver/solver_common.h"

namespace hrad {

namespace {

// The share of epsilon above which a link whose coefficient is not known
// (must_refine) is refined, on a bound of its power (see Decide()).
constexpr double kUnknownShare = 0.1;

}  // namespace

// As the standard solver's (SolverOptions::local_epsilon), on the power
// this shot sends: what leaves the smallest cluster holding both ends, as
// a share of what leaves the root.
double ShootingSolver::EpsilonWatts(uint32_t c) const {
  if (!options_.local_epsilon || !(root_unshot_power_ > 0.0)) return epsilon_watts_;
  const double power = static_cast<double>(hierarchy_.cluster(c).area * MaxChannel(cluster_u_[c]));
  return epsilon_watts_ * std::min(1.0, power / root_unshot_power_);
}

ShootingSolver::Step ShootingSolver::Decide(const HierLink& l, double* threshold) const {
  const NodeId r = l.receiver, s = l.emitter;
  const float rho_r = MaxChannel(hierarchy_.Reflectance(r));
  // A link whose point model does not hold (must_refine) is refined only
  // if it could carry more than kUnknownShare x epsilon: its coefficient is
  // at most 1 (the emitter filling the receiver's hemisphere), so
  // rho_R U_S A'_R bounds its power. It is refined blind once; then its
  // coefficient measured from its children decides as for any link
  // (overlap_measured; in the cache where it is not stored), so the
  // weaker later shots gather it whole: before this, the overlapping
  // clusters of a hall were split down to their polygons in every shot
  // (SH at 8 MiB: 70 s, 19.9 M rays; then 26 s, 9.3 M rays, RMS 0.443 ->
  // 0.439). A self-link starts from its recorded transfer (self_transfer_). Without these
  // every cluster's self-link and the overlapping pairs below it were
  // refined down to the polygons in every iteration, however little light
  // was left to shoot (SH, before to_come_: 6.3 M rays against 1.9 M at a
  // share of 1, 2.9 M at 0.1; RMS error 0.469, 0.532, 0.476).
  //
  // The power is this shot's and the ones still to come (to_come_): every
  // later shot from an emitter crosses its links at about the level decided
  // now (stored links are reused, and coarsened as its unshot falls), and
  // coarse links lose light; deciding on this shot's power alone made each
  // bounce coarser than the last (SH reflected 2.3% less light than with
  // the standard solver).
  if (l.is_self()) {
    const double power =
        to_come_ * static_cast<double>(rho_r * MaxChannel(cluster_u_[r.index()]) * hierarchy_.NodeArea(r));
    const double epsilon_watts = EpsilonWatts(r, r);
    if (threshold) *threshold = epsilon_watts;
    const bool want = l.must_refine() || power * static_cast<double>(l.unoccluded) > epsilon_watts;
    return want && Splittable(r, r.index()) ? Step::kSplitSelf : Step::kGather;  // a cluster: no floor
  }
  // BFA on the unshot power that this link would carry.
  const double power = CarriedPower(l);
  const uint32_t common = hierarchy_.CommonCluster(r, s);
  const double epsilon_watts = EpsilonWatts(common);
  if (threshold) *threshold = epsilon_watts;
  const bool must_refine = RefinesBlind(l, power, epsilon_watts);
  const bool want = WantsRefinement(l, power, epsilon_watts);
  const bool split_r = Splittable(r, common), split_s = Splittable(s, common);
  if (!want || (!split_r && !split_s)) return Step::kGather;
  if (split_r != split_s) return split_r ? Step::kSplitReceiver : Step::kSplitEmitter;
  if ((must_refine || l.overlap_measured()) && r.is_cluster() != s.is_cluster())
    return r.is_cluster() ? Step::kSplitReceiver : Step::kSplitEmitter;
  return hierarchy_.Radius(r) >= hierarchy_.Radius(s) ? Step::kSplitReceiver : Step::kSplitEmitter;
}

bool ShootingSolver::RefinesBlind(const HierLink& l, double power, double epsilon_watts) const {
  // A simplified cluster is a point by choice: near it the point model does
  // not hold, and refining the other end could never make it hold (the
  // other end would be split down to its smallest elements).
  const NodeId r = l.receiver, s = l.emitter;
  return l.must_refine() && power > kUnknownShare * epsilon_watts && !(r.is_cluster() && IsSimplified(r.index())) &&
         !(s.is_cluster() && IsSimplified(s.index()));
}

TransferEvaluator::SeenSamples ShootingSolver::ResolveVisibility(uint32_t id, uint32_t* rays) {
  HierLink& l = links_[id];
  TransferEvaluator::SeenSamples seen;
  if (!Deferred(l.visibility)) return {};
  if (l.visibility == kDeferredReversed) {  // found with the reverse's rays: its ends swap
    l.visibility = transfer_.DeferredVisibility(l.emitter, l.receiver, rays, &seen);
    std::swap(seen.receiver, seen.emitter);
  } else {
    l.visibility = transfer_.DeferredVisibility(l.receiver, l.emitter, rays, &seen);
  }
  emitter_seen_[id] = seen.emitter;
  return seen;
}

double ShootingSolver::CarriedPower(const HierLink& l) const { return CarriedPower(l, MaxChannel(Unshot(l.emitter))); }

double ShootingSolver::CarriedPower(const HierLink& l, float emitter_unshot) const {
  const float rho_r = MaxChannel(hierarchy_.Reflectance(l.receiver));
  return to_come_ * static_cast<double>(rho_r * emitter_unshot * EffectiveArea(hierarchy_, l.receiver, l.emitter));
}

}  // namespace hrad
