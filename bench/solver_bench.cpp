// Micro-benchmarks of the solver's parts: the contour kernel's edge angle
// (util/angle.h against libm's atan2), the form-factor kernels (point to
// polygon, adaptive polygon to polygon near and far, the fixed 2 x 2 rule),
// one gather, one push-pull, and a whole refinement pass, on the Cornell box
// refined at epsilon 1e-5 (245 K links, 9 K elements).
//
//   build/bench/solver_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "hrad/solver.h"
#include "scene/procedural.h"
#include "solver/hrc_solver.h"
#include "transport/form_factor.h"
#include "util/angle.h"
#include "util/random.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

using Quad = std::array<glm::vec3, 4>;
const Quad kReceiver = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(1, 1, 0), glm::vec3(0, 1, 0)};
const Quad kOpposite = {glm::vec3(0, 0, 1), glm::vec3(0, 1, 1), glm::vec3(1, 1, 1), glm::vec3(1, 0, 1)};
const Quad kAdjacent = {glm::vec3(0, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, 1, 1), glm::vec3(0, 0, 1)};
const Quad kFar = {glm::vec3(0, 0, 3), glm::vec3(0, 1, 3), glm::vec3(1, 1, 3), glm::vec3(1, 0, 3)};

// The edge angle of the contour kernel, atan2(|a x b|, a . b), over 4,096
// random directions of the upper half plane: libm (Arg 0) against
// AngleFromSinCos (Arg 1).
void BM_EdgeAngle(benchmark::State& state) {
  std::vector<double> ys, xs;
  Rng rng(3);
  for (int i = 0; i < 4096; ++i) {
    const double angle = 3.141592653589793 * rng.UniformDouble();
    ys.push_back(std::sin(angle));
    xs.push_back(std::cos(angle));
  }
  const bool fast = state.range(0) == 1;
  for (auto _ : state) {
    double sum = 0.0;
    for (size_t i = 0; i < ys.size(); ++i) sum += fast ? AngleFromSinCos(ys[i], xs[i]) : std::atan2(ys[i], xs[i]);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(ys.size()));
  state.SetLabel(fast ? "AngleFromSinCos" : "std::atan2");
}
BENCHMARK(BM_EdgeAngle)->Arg(0)->Arg(1);

void BM_PointToPolygon(benchmark::State& state) {
  double x = 0.0;
  for (auto _ : state) {
    x += 1e-9;
    benchmark::DoNotOptimize(transport::PointToPolygonFormFactor({0.5 + x, 0.5, 0.0}, {0, 0, 1}, kOpposite));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PointToPolygon);

void BM_PolygonToPolygon(benchmark::State& state) {
  const Quad& emitter = state.range(0) == 0 ? kOpposite : state.range(0) == 1 ? kAdjacent : kFar;
  int evaluations = 0;
  for (auto _ : state) {
    const transport::FormFactorResult r = transport::PolygonToPolygonFormFactor(kReceiver, emitter);
    evaluations = r.evaluations;
    benchmark::DoNotOptimize(r.value);
  }
  state.counters["kernels"] = evaluations;
  state.SetLabel(state.range(0) == 0 ? "opposite, unit distance" : state.range(0) == 1 ? "shared edge" : "3 apart");
}
BENCHMARK(BM_PolygonToPolygon)->Arg(0)->Arg(1)->Arg(2);

void BM_Rule2x2(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(transport::RuleFormFactor(kReceiver, kFar, 2));
}
BENCHMARK(BM_Rule2x2);

// A Cornell box solver refined at epsilon 1e-5, built once.
struct Refined {
  Scene scene = MakeCornellBox();
  std::unique_ptr<Visibility> visibility;
  std::unique_ptr<HrcSolver> solver;
  Refined() {
    (void)ValidateScene(scene, "cornell");
    auto built = Visibility::Build(scene);
    visibility = std::move(*built);
    SolverOptions o;
    o.epsilon = 1e-5;
    solver = std::make_unique<HrcSolver>(scene, *visibility, o);
    for (int i = 0; i < 3; ++i) solver->Refine(), solver->Gather(), solver->PushPull();
  }
};
Refined& Cornell() {
  static Refined r;
  return r;
}

void BM_Gather(benchmark::State& state) {
  HrcSolver& s = *Cornell().solver;
  for (auto _ : state) s.Gather();
  state.counters["links"] = static_cast<double>(s.links().size());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(s.links().size()));
}
BENCHMARK(BM_Gather)->Unit(benchmark::kMillisecond);

void BM_PushPull(benchmark::State& state) {
  HrcSolver& s = *Cornell().solver;
  s.Gather();
  for (auto _ : state) benchmark::DoNotOptimize(s.PushPull());
  state.counters["elements"] = static_cast<double>(s.hierarchy().element_count());
}
BENCHMARK(BM_PushPull)->Unit(benchmark::kMillisecond);

// The first refinement pass from the root self-link down, epsilon 1e-4
// (a fresh solver each time; its construction is not timed).
void BM_RefineFromRoot(benchmark::State& state) {
  Refined& r = Cornell();
  uint64_t links = 0;
  for (auto _ : state) {
    state.PauseTiming();
    SolverOptions o;
    o.epsilon = 1e-4;
    HrcSolver s(r.scene, *r.visibility, o);
    state.ResumeTiming();
    s.Refine();
    links = s.links().size();
  }
  state.counters["links"] = static_cast<double>(links);
}
BENCHMARK(BM_RefineFromRoot)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hrad

BENCHMARK_MAIN();
