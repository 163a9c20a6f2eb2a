#include "solver/memory_plan.h"

#include <algorithm>
#include <cmath>

namespace hrad {
namespace {

// Measured on 2 cores, 2026-12-25, peak RSS of `hrad solve S.glb -o lit.glb`
// at the default epsilon (2e-4) per input polygon: the standard solver
// 2.49 KB on SH, 2.08 on MH, 2.10 on CH; the shooting solver 3.08 KB on SH,
// 2.61 on MH, 2.49 on CH. Each estimate takes its solver's largest with
// 40% and 30% more: too low, a solve is killed; too high, one that would
// have fitted runs out of core, slower.
constexpr double kInCorePerPolygonHrc = 3584.0;
constexpr double kInCorePerPolygonShoot = 4096.0;
constexpr double kDefaultEpsilon = 2e-4;
// A finer epsilon makes more links, (2e-4 / epsilon)^x times the default's
// estimate. The shooting solver's x = 0.6 (from the standard solver's peaks
// before it weighed partly blocked links: SH 167, 313 and 1,258 MB at 2e-4,
// 5e-5 and 1e-5). The standard solver's 0.75 since it weighs them
// (SolverOptions::partial_visibility_weight, which refines more the finer
// epsilon is): SH 214 MB at 2e-4 and 1,771 MB at 1e-5 (26.0 KB a polygon
// past the process against an estimate of 33.9; at 0.6, 21.6 would have
// been too low); MH 419 MB and CH 1,705 MB at 2e-4 (2.2 and 2.4 KB against
// 3.5). Coarser than the default, no less than the default's: the
// structures per polygon stay.
constexpr double kEpsilonExponentHrc = 0.75;
constexpr double kEpsilonExponentShoot = 0.6;
// The process beside the solver's structures: the binary, its libraries,
// thread stacks, the allocator's own, the load's buffers (the Cornell box
// solves in 27 MB; SH at 6 MiB peaks at 29 MB with 11 MB of budget and
// visibility structure).
constexpr double kProcessBytes = 32.0 * 1048576.0;
// Outside every budget: Embree's BVH and the scene's positions and indices
// it reads in place, 91 bytes a polygon on XL (61 + 30), 71-75 on the
// smaller halls.
constexpr double kVisibilityPerPolygon = 96.0;
// The budget's resident peak runs a little over it (XL at 1 GiB: 1.013x).
constexpr double kBudgetOvershoot = 1.05;
// Just above what a solve takes before any link (60-64 bytes a polygon) it
// stores almost no link and pages all the time: the least budget it is
// given is the least a hall was measured to solve under (MH at 12 MiB, 72
// bytes a polygon: RMS 0.3204 against 0.2818 at 16 MiB and 0.2573 in core;
// doc/storage.md, "The floor"). A tighter limit is refused.
constexpr double kLeastBudgetPerPolygon = 72.0;
constexpr double kLeastBudget = 4.0 * 1048576.0;

}  // namespace

MemoryPlan PlanMemory(uint64_t input_polygons, double epsilon, Algorithm algorithm, uint64_t limit_bytes) {
  MemoryPlan plan;
  const double polygons = static_cast<double>(input_polygons);
  const double exponent = algorithm == Algorithm::kHrc ? kEpsilonExponentHrc : kEpsilonExponentShoot;
  const double finer = epsilon > 0.0 ? std::max(1.0, std::pow(kDefaultEpsilon / epsilon, exponent)) : 1.0;
  const double per_polygon = algorithm == Algorithm::kHrc ? kInCorePerPolygonHrc : kInCorePerPolygonShoot;
  plan.in_core_bytes = static_cast<uint64_t>(kProcessBytes + polygons * per_polygon * finer);
  const double outside = kProcessBytes + polygons * kVisibilityPerPolygon;
  const double least_budget = std::max(kLeastBudget, polygons * kLeastBudgetPerPolygon);
  plan.least_limit_bytes = static_cast<uint64_t>(std::ceil((outside + kBudgetOvershoot * least_budget) / kMemoryLimitShare));
  if (limit_bytes == 0) return plan;
  const double usable = kMemoryLimitShare * static_cast<double>(limit_bytes);
  if (static_cast<double>(plan.in_core_bytes) <= usable) return plan;
  const double budget = (usable - outside) / kBudgetOvershoot;
  if (budget < least_budget) {
    plan.kind = MemoryPlan::Kind::kTooLarge;
    return plan;
  }
  plan.kind = MemoryPlan::Kind::kOutOfCore;
  // Whole MiB: a readable figure, and one that a few pages more or less of
  // available memory do not move.
  constexpr uint64_t kMiB = 1048576;
  plan.budget_bytes = static_cast<uint64_t>(budget) / kMiB * kMiB;
  if (plan.budget_bytes == 0) plan.budget_bytes = static_cast<uint64_t>(budget);
  return plan;
}

}  // namespace hrad
