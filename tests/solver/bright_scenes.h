// Closed bright scenes for the stopping and energy tests: the furnace and
// the bright room (MakeBrightRoom), named "furnace<rho>" and "room<rho>",
// and their area-weighted mean radiosity after a solve. Both are closed and
// of one reflectance, so the exact mean is (emitted power) / ((1 - rho) x
// area) (bench/convergence prints the same figures).
#pragma once

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "hrad/solver.h"
#include "scene/procedural.h"
#include "solver/solver_common.h"

namespace hrad::testing {

inline Scene MakeBrightScene(const std::string& name) {
  const bool furnace = name.rfind("furnace", 0) == 0;
  const float rho = std::stof(name.substr(furnace ? 7 : 4));
  return furnace ? MakeFurnace(rho, 1.f) : MakeBrightRoom(rho);
}

// (emitted power) / ((1 - rho) x area): exact for these closed scenes of one reflectance.
inline double ExactMeanRadiosity(const Scene& scene) { return BoundMeanRadiosity(scene).x; }

struct MeanRadiosity {
  double mean = 0.0;
  SolveStats stats;
};

// Solves and returns the leaves' area-weighted mean radiosity (red channel:
// the scenes are grey); every leaf finite and non-negative.
inline MeanRadiosity SolveMean(const Scene& scene, const SolverOptions& options) {
  MeanRadiosity r;
  auto solution = Solve(scene, options, &r.stats);
  EXPECT_TRUE(solution.ok()) << solution.status().message();
  if (!solution.ok()) return r;
  double power = 0.0, area = 0.0;
  (*solution)->ForEachLeaf([&](const LeafPatch& p) {
    EXPECT_TRUE(std::isfinite(p.radiosity.x) && p.radiosity.x >= 0.f) << "polygon " << p.polygon;
    power += static_cast<double>(p.radiosity.x) * static_cast<double>(p.area);
    area += static_cast<double>(p.area);
  });
  r.mean = power / area;
  return r;
}

// The default options' mean against the same options' at tolerance 1e-7:
// the stopping rule's error (relative), and whether the default solve
// said it had converged.
struct StopError {
  double error = 0.0;
  bool converged = false;
};

inline StopError StopsNearConverged(const std::string& scene_name, Algorithm algorithm) {
  const Scene scene = MakeBrightScene(scene_name);
  SolverOptions defaults;
  defaults.algorithm = algorithm;
  SolverOptions tight = defaults;
  tight.tolerance = 1e-7;
  tight.max_iterations = 20000;
  const MeanRadiosity d = SolveMean(scene, defaults), c = SolveMean(scene, tight);
  std::printf("%s %s: mean %.4f, converged %.4f (%+.3f%%), exact %.4f; %d iterations, converged after %d\n",
              scene_name.c_str(), algorithm == Algorithm::kHrc ? "hrc" : "shoot", d.mean, c.mean,
              100.0 * (d.mean / c.mean - 1.0), ExactMeanRadiosity(scene), d.stats.iterations, c.stats.iterations);
  return {d.mean / c.mean - 1.0, d.stats.converged};
}

// One case of the stopping tests (TEST_P), named for the test list as
// e.g. room0_95_shoot.
struct BrightCase {
  const char* scene;
  Algorithm algorithm;
};
inline std::string BrightCaseName(const ::testing::TestParamInfo<BrightCase>& info) {
  std::string name = std::string(info.param.scene) + (info.param.algorithm == Algorithm::kHrc ? "_hrc" : "_shoot");
  for (char& c : name)
    if (c == '.') c = '_';
  return name;
}

}  // namespace hrad::testing
