// Form-factor sums in the closed furnace: every leaf of a closed enclosure
// should gather a coefficient sum of exactly 1. Prints their area-weighted
// mean, spread and extremes, and the solved radiosity against E / (1 - R),
// for a sweep of epsilon. Diagnostic of the solver's energy conservation.
//   furnace_sums [reflectance] [visibility_samples] [variation_tolerance] [epsilon] [off: no leaf correction]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "hrad/solver.h"
#include "scene/procedural.h"
#include "solver/hrc_solver.h"
#include "visibility/visibility.h"

int main(int argc, char** argv) {
  using namespace hrad;
  const float reflectance = argc > 1 ? std::strtof(argv[1], nullptr) : 0.9f;
  const int samples = argc > 2 ? std::atoi(argv[2]) : 4;
  const double variation = argc > 3 ? std::strtod(argv[3], nullptr) : 0.0;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  Scene scene = MakeFurnace(reflectance, 1.f);
  auto visibility = Visibility::Build(scene);
  if (!visibility.ok()) return 1;
  const double expected = 1.0 / (1.0 - static_cast<double>(reflectance));
  std::printf("%8s %8s %8s %10s %10s %10s %10s %10s %10s %8s\n", "epsilon", "leaves", "links", "mean S-1", "rms S-1",
              "min S", "max S", "B mean err", "B max err", "time s");
  std::vector<double> epsilons = {1e-3, 1e-4, 1e-5};
  if (argc > 4) epsilons.assign(1, std::strtod(argv[4], nullptr));
  for (double epsilon : epsilons) {
    SolverOptions options;
    options.epsilon = epsilon;
    options.tolerance = 1e-5;
    options.visibility_samples = samples;
    options.variation_tolerance = variation;
    options.leaf_correction = !(argc > 5 && std::string(argv[5]) == "off");
    const auto start = std::chrono::steady_clock::now();
    HrcSolver solver(scene, **visibility, options);
    SolveStats stats;
    if (!solver.Run(stats, {}).ok()) return 1;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::vector<float> sums = solver.CoefficientSums();
    const Hierarchy& h = solver.hierarchy();
    double area = 0.0, mean = 0.0, sq = 0.0, b_mean = 0.0, b_max = 0.0, lo = 1e9, hi = -1e9;
    size_t leaves = 0;
    for (uint32_t e = 0; e < h.element_count(); ++e) {
      if (!h.IsLeaf(e)) continue;
      ++leaves;
      const double a = static_cast<double>(h.Area(e)), s = static_cast<double>(sums[e]) - 1.0;
      const double b = static_cast<double>(solver.state().element_radiosity[e].x) / expected - 1.0;
      area += a, mean += a * s, sq += a * s * s, b_mean += a * b;
      b_max = std::max(b_max, std::abs(b));
      lo = std::min(lo, s + 1.0), hi = std::max(hi, s + 1.0);
    }
    std::printf("%8.0e %8zu %8llu %10.2e %10.2e %10.4f %10.4f %9.3f%% %9.3f%% %8.2f\n", epsilon, leaves,
                static_cast<unsigned long long>(stats.links), mean / area, std::sqrt(sq / area), lo, hi,
                100.0 * b_mean / area, 100.0 * b_max, seconds);
  }
  return 0;
}
