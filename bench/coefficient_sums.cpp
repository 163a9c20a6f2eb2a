// Coefficient sums against hemisphere coverage, for any scene: the
// standard solver at the defaults (or a given epsilon), then per leaf its
// coefficient sum S (the irradiance it would gather if every node had
// radiosity 1) against T, the fraction of cosine-weighted rays from the leaf
// that land on the front of a polygon (a ray on a back face or escaping
// sees nothing). Exact transport has S = T at every leaf; the area-weighted
// mean of S - T is the light the links lose (or gain), its spread what
// compounds into an energy gain in bright closed scenes. Diagnostic of
// issue 15 (energy and hall darkness). T comes from EstimateCoverage
// (transport/hemisphere_coverage.h) with all its rays cast.
//   coefficient_sums SCENE [epsilon] [rays per leaf] [level: SolverOptions::level_sums]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/diagnostic_scene.h"
#include "hrad/scene_io.h"
#include "hrad/solver.h"
#include "solver/hrc_solver.h"
#include "transport/hemisphere_coverage.h"
#include "util/parallel.h"
#include "visibility/visibility.h"

int main(int argc, char** argv) {
  using namespace hrad;
  if (argc < 2) {
    std::fprintf(stderr, "usage: coefficient_sums SCENE [epsilon] [rays per leaf]\n");
    return 2;
  }
  auto loaded = LoadDiagnosticScene(argv[1]);
  if (!loaded) return 1;
  SolverOptions options;
  if (argc > 2) options.epsilon = std::strtod(argv[2], nullptr);
  const int rays_per_leaf = argc > 3 ? std::max(1, std::atoi(argv[3])) : 64;
  options.level_sums = argc > 4 && std::string(argv[4]) == "level";
  if (const char* v = std::getenv("HRAD_VISIBILITY_SAMPLES")) options.visibility_samples = std::atoi(v);
  if (const char* v = std::getenv("HRAD_VARIATION_TOLERANCE")) options.variation_tolerance = std::atof(v);
  HrcSolver solver(loaded->scene, *loaded->visibility, options);
  SolveStats stats;
  if (!solver.Run(stats, {}).ok()) return 1;
  const std::vector<float> sums = solver.CoefficientSums();
  const Hierarchy& h = solver.hierarchy();

  std::vector<uint32_t> leaves;
  for (uint32_t e = 0; e < h.element_count(); ++e)
    if (h.IsLeaf(e)) leaves.push_back(e);
  std::vector<float> coverage(leaves.size());
  EstimateCoverage(h, *loaded->visibility, leaves, coverage, ThreadPool::Default(),
                   {.first_rays = static_cast<uint32_t>(rays_per_leaf), .more_rays = 0});
  double area = 0, s_mean = 0, t_mean = 0, d_mean = 0, d_sq = 0;
  double closed_area = 0, closed_s = 0, closed_sq = 0;
  for (size_t k = 0; k < leaves.size(); ++k) {
    const uint32_t e = leaves[k];
    const double tk = static_cast<double>(coverage[k]);
    const double a = static_cast<double>(h.Area(e)), s = static_cast<double>(sums[e]);
    area += a, s_mean += a * s, t_mean += a * tk, d_mean += a * (s - tk), d_sq += a * (s - tk) * (s - tk);
    if (coverage[k] == 1.f) closed_area += a, closed_s += a * (s - 1.0), closed_sq += a * (s - 1.0) * (s - 1.0);
  }
  // By the way the leaf's polygon faces: up, down, sideways.
  {
    const char* names[3] = {"facing up", "facing down", "sideways"};
    double ga[3] = {0, 0, 0}, gs[3] = {0, 0, 0}, gt[3] = {0, 0, 0};
    for (size_t k = 0; k < leaves.size(); ++k) {
      const uint32_t e = leaves[k];
      const float ny = h.Normal(e).y;
      const int g = ny > 0.7f ? 0 : (ny < -0.7f ? 1 : 2);
      const double a = static_cast<double>(h.Area(e));
      ga[g] += a, gs[g] += a * static_cast<double>(sums[e]), gt[g] += a * static_cast<double>(coverage[k]);
    }
    for (int g = 0; g < 3; ++g)
      if (ga[g] > 0)
        std::printf("  %-12s %5.1f%% of the area: mean S %.4f, mean T %.4f, S-T %+.4f\n", names[g], 100.0 * ga[g] / area,
                    gs[g] / ga[g], gt[g] / ga[g], (gs[g] - gt[g]) / ga[g]);
  }
  // By cell of a grid over the floor plan (HRAD_GRID=N: N x N cells), sideways leaves only.
  if (const char* grid = std::getenv("HRAD_GRID")) {
    const int n = std::max(1, std::atoi(grid));
    const ClusterNode& root = h.cluster(0);
    std::vector<double> ca(static_cast<size_t>(n * n), 0.0), cd(static_cast<size_t>(n * n), 0.0);
    for (size_t k = 0; k < leaves.size(); ++k) {
      const uint32_t e = leaves[k];
      if (std::abs(h.Normal(e).y) > 0.7f) continue;
      const glm::vec3 c = h.Center(NodeId::Element(e));
      const int i = std::clamp(static_cast<int>((c.x - root.lo.x) / (root.hi.x - root.lo.x) * static_cast<float>(n)), 0, n - 1);
      const int j = std::clamp(static_cast<int>((c.z - root.lo.z) / (root.hi.z - root.lo.z) * static_cast<float>(n)), 0, n - 1);
      const double a = static_cast<double>(h.Area(e));
      ca[static_cast<size_t>(j * n + i)] += a;
      cd[static_cast<size_t>(j * n + i)] += a * (static_cast<double>(sums[e]) - static_cast<double>(coverage[k]));
    }
    for (int j = 0; j < n; ++j) {
      std::printf("  sideways S-T by cell, row %d:", j);
      for (int i = 0; i < n; ++i) std::printf(" %+.4f", cd[static_cast<size_t>(j * n + i)] / std::max(1e-9, ca[static_cast<size_t>(j * n + i)]));
      std::printf("\n");
    }
  }
  std::printf("%s: epsilon %g%s, %zu leaves, %zu links, %d rays a leaf\n", argv[1], options.epsilon,
              options.level_sums ? " (levelled sums)" : "", leaves.size(), stats.links, rays_per_leaf);
  std::printf("area-weighted: mean S %.4f, mean T %.4f, mean S-T %+.4f, rms S-T %.4f\n", s_mean / area,
              t_mean / area, d_mean / area, std::sqrt(d_sq / area));
  if (closed_area > 0)
    std::printf("leaves whose rays all hit a front (%.1f%% of the area): mean S-1 %+.4f, rms S-1 %.4f\n",
                100.0 * closed_area / area, closed_s / closed_area, std::sqrt(closed_sq / closed_area));
  return 0;
}
