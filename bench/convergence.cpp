// Stopping and energy at the defaults, in closed bright scenes: the furnace
// (B = E / (1 - rho) everywhere) and the bright room (MakeBrightRoom), for
// both solvers. Both are closed and of one reflectance, so the mean
// radiosity is exactly (emitted power) / ((1 - rho) x area). Each is solved with the default options and again with a tolerance
// of 1e-7 (the converged result the stopping rule must be close to), and the
// area-weighted mean radiosity of each is printed with its error, the worst
// leaf and the worst polygon (its area-weighted mean) against the analytic
// value (furnace), iterations and time.
//   convergence [--level-sums] [--no-conserve-delivery] [--plain-bfa] [scene ...]   scenes: furnace0.9 furnace0.99 room0.95 room0.99 (default: all)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "hrad/solver.h"
#include "scene/procedural.h"
#include "solver/solver_common.h"

namespace {

using namespace hrad;

struct Result {
  double mean_b = 0.0, worst_leaf = 0.0, worst_polygon = 0.0, seconds = 0.0;
  int iterations = 0;
  bool converged = false, sane = true;
};

// uniform > 0: every leaf's exact radiosity (the furnace).
Result Run(const Scene& scene, SolverOptions options, double uniform) {
  Result r;
  SolveStats stats;
  const auto start = std::chrono::steady_clock::now();
  auto solution = Solve(scene, options, &stats);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!solution.ok()) {
    std::fprintf(stderr, "solve failed: %s\n", solution.status().message().c_str());
    r.sane = false;
    return r;
  }
  double power = 0.0, area = 0.0;
  std::vector<double> polygon_power(scene.polygon_count()), polygon_area(scene.polygon_count());
  (*solution)->ForEachLeaf([&](const LeafPatch& p) {
    const double b = static_cast<double>(p.radiosity.x);
    if (!std::isfinite(b) || b < 0.0) r.sane = false;
    power += b * static_cast<double>(p.area);
    area += static_cast<double>(p.area);
    polygon_power[p.polygon] += b * static_cast<double>(p.area);
    polygon_area[p.polygon] += static_cast<double>(p.area);
    if (uniform > 0.0) r.worst_leaf = std::max(r.worst_leaf, std::abs(b / uniform - 1.0));
  });
  r.mean_b = power / area;
  for (size_t p = 0; uniform > 0.0 && p < polygon_area.size(); ++p)
    if (polygon_area[p] > 0.0)
      r.worst_polygon = std::max(r.worst_polygon, std::abs(polygon_power[p] / polygon_area[p] / uniform - 1.0));
  r.iterations = stats.iterations;
  r.converged = stats.converged;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::vector<std::string> names = {"furnace0.9", "furnace0.99", "room0.95", "room0.99"};
  bool level_sums = false;  // --level-sums: SolverOptions::level_sums (the standard solver; shooting ignores it)
  std::vector<std::string> args(argv + 1, argv + argc);
  bool conserve_delivery = true;  // --no-conserve-delivery: SolverOptions::conserve_delivery off (as before it)
  bool plain_bfa = false;  // --plain-bfa: SolverOptions::partial_visibility_weight 1 (as before it)
  while (!args.empty() &&
         (args.front() == "--level-sums" || args.front() == "--no-conserve-delivery" || args.front() == "--plain-bfa")) {
    if (args.front() == "--plain-bfa") {
      plain_bfa = true;
    } else {
      (args.front() == "--level-sums" ? level_sums : conserve_delivery) = args.front() == "--level-sums";
    }
    args.erase(args.begin());
  }
  if (!args.empty()) names = args;
  std::printf("%-12s %-6s %10s %10s %9s %9s %11s %9s %6s %8s %6s %8s\n", "scene", "solver", "mean B", "converged",
              "error", "analytic", "worst leaf", "worst pol", "iters", "time s", "iters*", "time* s");
  for (const std::string& name : names) {
    const bool furnace = name.rfind("furnace", 0) == 0;
    const float rho = std::stof(name.substr(furnace ? 7 : 4));
    const Scene scene = furnace ? MakeFurnace(rho, 1.f) : MakeBrightRoom(rho);
    const double analytic = BoundMeanRadiosity(scene).x;  // exact: closed, one reflectance
    const double uniform = furnace ? analytic : 0.0;
    for (Algorithm algorithm : {Algorithm::kHrc, Algorithm::kShoot}) {
      SolverOptions defaults;
      defaults.algorithm = algorithm;
      defaults.level_sums = level_sums && algorithm == Algorithm::kHrc;
      defaults.conserve_delivery = conserve_delivery;
      if (plain_bfa) defaults.partial_visibility_weight = 1.0;
      if (level_sums && algorithm != Algorithm::kHrc) continue;
      SolverOptions tight = defaults;
      tight.tolerance = 1e-7;
      tight.max_iterations = 20000;
      const Result d = Run(scene, defaults, uniform), c = Run(scene, tight, uniform);
      std::printf("%-12s %-6s %10.4f %10.4f %8.2f%% %8.2f%% %10.2f%% %8.2f%% %6d %8.2f %6d %8.2f%s%s\n", name.c_str(),
                  algorithm == Algorithm::kHrc ? "hrc" : "shoot", d.mean_b, c.mean_b,
                  100.0 * (d.mean_b / c.mean_b - 1.0), 100.0 * (d.mean_b / analytic - 1.0),
                  100.0 * d.worst_leaf, 100.0 * d.worst_polygon, d.iterations, d.seconds, c.iterations, c.seconds,
                  d.converged ? "" : " (not converged)", d.sane && c.sane ? "" : " (NaN or negative)");
    }
  }
  return 0;
}
