// Sum levelling for the standard solver (SolverOptions::level_sums;
// doc/solver.md, "Levelled sums").
//
// A leaf k gathers through its own links and its ancestors'; with every
// leaf at radiosity 1 it would gather S_k, its coefficient sum. Exact
// transport gathers T_k, the part of its hemisphere that sees polygon
// fronts: 1 in a closed region. Pushing a parent's average coefficient down
// to its leaves spreads their sums around the right mean (furnace at the
// defaults: 7% RMS), and since a leaf with a large sum also emits through
// links with large sums, the spread is an energy gain growing as
// rho / (1 - rho). Levelling gives each leaf a factor d_k that scales what
// it gathers and what it emits alike (so A_k F_kj stays symmetric), chosen
// so that every closed leaf's sum d_k S_k[d] equals the mean raw sum of
// the closed leaves of its polygon: the spread inside a polygon goes, its
// coupling to the rest of the scene stays. Leaves that see an opening or a
// back face keep d = 1 (their T is uncertain, and a noisy target would
// bring its own gain). d solves d_k S_k[d] = target_k by the symmetric
// Sinkhorn step d <- sqrt(d target / S[d]), each S[d] a gather and a push
// of unit radiosity (no ray), warm-started from the last refinement's d.
#include <algorithm>
#include <cmath>

#include "solver/hrc_solver.h"
#include "transport/hemisphere_coverage.h"

namespace hrad {

glm::vec3 HrcSolver::PullUnit(NodeId node) {
  if (node.is_cluster()) {
    const ClusterNode& cl = hierarchy_.cluster(node.index());
    glm::vec3 sum(0.f);
    for (NodeId child : hierarchy_.children(cl)) sum += hierarchy_.NodeArea(child) * PullUnit(child);
    const glm::vec3 b = cl.area > 0.f ? sum / cl.area : glm::vec3(0.f);
    state_.cluster_radiosity[node.index()] = b;
    return b;
  }
  const uint32_t e = node.index();
  const uint32_t first = hierarchy_.first_child(e);
  if (first == kNoChild) {
    state_.element_radiosity[e] = glm::vec3(1.f);
    return glm::vec3(leaf_scale_.empty() ? 1.f : leaf_scale_[e]);
  }
  glm::vec3 sum(0.f);
  float area = 0.f;
  for (uint32_t k = 0; k < 4; ++k) {
    sum += hierarchy_.Area(first + k) * PullUnit(NodeId::Element(first + k));
    area += hierarchy_.Area(first + k);
  }
  const glm::vec3 b = area > 0.f ? sum / area : glm::vec3(0.f);
  state_.element_radiosity[e] = b;
  return b;
}

std::vector<float> HrcSolver::UnitSums() {
  const RadiosityState saved = state_;
  const GatherMethod gather = options_.gather;
  options_.gather = GatherMethod::kJacobi;  // every link reads the unit radiosity
  PullUnit(hierarchy_.root());
  Gather();
  unit_pass_ = true;
  PushPull();
  unit_pass_ = false;
  options_.gather = gather;
  std::vector<float> sums(hierarchy_.element_count(), 0.f);
  for (uint32_t e = 0; e < sums.size(); ++e)
    if (hierarchy_.IsLeaf(e)) sums[e] = state_.element_irradiance[e].x;
  state_ = saved;
  return sums;
}

void HrcSolver::LevelSums() {
  const size_t ne = hierarchy_.element_count();
  // Which leaves are closed: 16 rays each, once per leaf (leaves are never
  // merged again in this solver).
  std::vector<uint32_t> unseen;
  for (uint32_t e = 0; e < ne; ++e)
    if (hierarchy_.IsLeaf(e) && coverage_[e] < 0.f) unseen.push_back(e);
  std::vector<float> seen(unseen.size());
  rays_ += EstimateCoverage(hierarchy_, visibility_, unseen, seen, *pool_, {.first_rays = 16, .more_rays = 0});
  for (size_t i = 0; i < unseen.size(); ++i) coverage_[unseen[i]] = seen[i] == 1.f ? 1.f : 0.f;

  // The targets: per polygon, the area-weighted mean raw sum (d = 1) of its closed leaves.
  std::vector<float> d = leaf_scale_;
  std::fill(leaf_scale_.begin(), leaf_scale_.end(), 1.f);
  const std::vector<float> raw = UnitSums();
  leaf_scale_ = std::move(d);
  std::vector<double> sum(scene_.polygon_count(), 0.0), area(scene_.polygon_count(), 0.0);
  double closed_area = 0.0;
  for (uint32_t e = 0; e < ne; ++e) {
    if (!hierarchy_.IsLeaf(e) || coverage_[e] != 1.f) continue;
    const double a = static_cast<double>(hierarchy_.Area(e));
    sum[hierarchy_.polygon_of(e)] += a * static_cast<double>(raw[e]);
    area[hierarchy_.polygon_of(e)] += a;
    closed_area += a;
  }
  if (!(closed_area > 0.0)) return;
  // Sinkhorn rounds until the closed leaves' sums are within 1e-4 of their
  // targets on average (each round halves the distance; a warm start from
  // the last refinement's factors needs one or two).
  constexpr int kMaxRounds = 8;
  constexpr double kTolerance = 1e-4;
  for (int round = 0; round < kMaxRounds; ++round) {
    const std::vector<float> s = UnitSums();
    double off = 0.0;
    for (uint32_t e = 0; e < ne; ++e) {
      if (!hierarchy_.IsLeaf(e) || coverage_[e] != 1.f || !(s[e] > 0.f)) continue;
      const uint32_t p = hierarchy_.polygon_of(e);
      const float target = static_cast<float>(sum[p] / area[p]);
      off += static_cast<double>(hierarchy_.Area(e) * std::abs(leaf_scale_[e] * s[e] - target));
      // Bounded: a leaf's factor stays within a factor of 4 of 1.
      leaf_scale_[e] = std::clamp(std::sqrt(leaf_scale_[e] * target / s[e]), 0.25f, 4.f);
    }
    if (off / closed_area < kTolerance) break;
  }
}

}  // namespace hrad
