// Analytic checks of the standard solver: the closed furnace and energy balance.
#include <cmath>

#include <gtest/gtest.h>

#include "hrad/solver.h"
#include "scene/procedural.h"
#include "solver/hrc_solver.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

struct FurnaceCase {
  float reflectance;
  double tolerance;  // relative, per input polygon
  double epsilon;    // refinement threshold
  bool leaf_correction;
  double leaf_tolerance;  // relative, per leaf (<= 0: not asserted)
};

class FurnaceTest : public ::testing::TestWithParam<FurnaceCase> {};

TEST_P(FurnaceTest, RadiosityIsEmissionOverOneMinusReflectance) {
  const FurnaceCase c = GetParam();
  Scene scene = MakeFurnace(c.reflectance, 1.f);
  ASSERT_TRUE(ValidateScene(scene, "furnace").ok());
  SolverOptions options;
  options.tolerance = 1e-4;
  options.epsilon = c.epsilon;
  options.leaf_correction = c.leaf_correction;
  SolveStats stats;
  auto solution = Solve(scene, options, &stats);
  ASSERT_TRUE(solution.ok()) << solution.status().message();
  const double expected = 1.0 / (1.0 - static_cast<double>(c.reflectance));
  // Per input polygon, the area-averaged radiosity; per leaf, sanity.
  std::vector<glm::dvec3> power(scene.polygon_count(), glm::dvec3(0.0));
  std::vector<double> area(scene.polygon_count(), 0.0);
  size_t leaves = 0;
  double worst_leaf = 0.0;
  (*solution)->ForEachLeaf([&](const LeafPatch& p) {
    ++leaves;
    for (int ch = 0; ch < 3; ++ch) {
      ASSERT_TRUE(std::isfinite(p.radiosity[ch]));
      ASSERT_GE(p.radiosity[ch], 0.f);
      worst_leaf = std::max(worst_leaf, std::abs(static_cast<double>(p.radiosity[ch]) / expected - 1.0));
    }
    power[p.polygon] += glm::dvec3(p.radiosity) * static_cast<double>(p.area);
    area[p.polygon] += static_cast<double>(p.area);
  });
  for (size_t poly = 0; poly < scene.polygon_count(); ++poly)
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(power[poly][ch] / area[poly], expected, c.tolerance * expected) << "polygon " << poly;
  EXPECT_GT(leaves, 6u);  // the faces were refined: the averages are not trivially exact
  if (c.leaf_tolerance > 0.0) {
    EXPECT_LT(worst_leaf, c.leaf_tolerance);
  }
  std::printf("R=%.2f: %zu leaves, %llu links, %d iterations, worst leaf deviation %.2f%%\n",
              static_cast<double>(c.reflectance), leaves, static_cast<unsigned long long>(stats.links),
              stats.iterations, 100.0 * worst_leaf);
  EXPECT_TRUE(stats.converged) << "residual " << stats.residual << " after " << stats.iterations;
}

// With the leaf kernel correction, every leaf within 0.5% (measured: 0.004%
// at R = 0.9, 0.23% at R = 0.99; bench/furnace_sums). Plain HRC holds R = 0.5
// per polygon at epsilon 1e-5 but not R = 0.9 (3.9% high at 1e-4, 0.8% at
// 1e-5): see LeafKernelCorrectionMakesEveryLeafSumToOne below.
INSTANTIATE_TEST_SUITE_P(Reflectances, FurnaceTest,
                         ::testing::Values(FurnaceCase{0.5f, 0.005, 1e-5, false, 0.0},
                                           FurnaceCase{0.5f, 0.005, 1e-3, true, 0.005},
                                           FurnaceCase{0.9f, 0.005, 1e-3, true, 0.005},
                                           FurnaceCase{0.99f, 0.02, 1e-2, true, 0.01}));

// In a closed enclosure every leaf's coefficients sum to 1. Plain HRC
// pushes an ancestor's average coefficient to leaves that see the adjacent
// faces quite differently (sums from 0.85 to 1.40 at epsilon 1e-3); with
// the correction every leaf's sum is within 0.14% (the bilinear fits and
// fixed rules of src/solver/leaf_correction.cpp).
TEST(FurnaceSums, LeafKernelCorrectionMakesEveryLeafSumToOne) {
  Scene scene = MakeFurnace(0.9f, 1.f);
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  for (bool correction : {false, true}) {
    SolverOptions options;
    options.epsilon = 1e-3;
    options.leaf_correction = correction;
    HrcSolver solver(scene, **visibility, options);
    SolveStats stats;
    ASSERT_TRUE(solver.Run(stats, {}).ok());
    const std::vector<float> sums = solver.CoefficientSums();
    float lo = 2.f, hi = 0.f;
    for (uint32_t e = 0; e < solver.hierarchy().element_count(); ++e)
      if (solver.hierarchy().IsLeaf(e)) lo = std::min(lo, sums[e]), hi = std::max(hi, sums[e]);
    if (correction) {
      EXPECT_GT(lo, 0.998f);
      EXPECT_LT(hi, 1.002f);
    } else {
      EXPECT_LT(lo, 0.95f);  // the spread the correction removes
      EXPECT_GT(hi, 1.05f);
    }
  }
}

// Levelled sums (SolverOptions::level_sums) at the default epsilon: the
// furnace's leaves are all closed and its six faces alike, so every leaf's
// sum goes to its face's mean (1 within the links' errors), and the
// radiosity to E / (1 - R) everywhere. Plain HRC is 5.6% high at 0.9 where
// nothing scales what it delivers (SolverOptions::conserve_delivery); with
// the scale its mean is right, but not its leaves: they spread as their
// sums do.
TEST(FurnaceSums, LevelledSumsMakeTheFurnaceExact) {
  Scene scene = MakeFurnace(0.9f, 1.f);
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  double plain_worst = 0.0;
  for (bool level : {false, true}) {
    SolverOptions options;
    options.level_sums = level;
    HrcSolver solver(scene, **visibility, options);
    SolveStats stats;
    ASSERT_TRUE(solver.Run(stats, {}).ok());
    const Hierarchy& h = solver.hierarchy();
    const std::vector<float> sums = solver.CoefficientSums();
    double worst_sum = 0.0, mean_off = 0.0, worst_b = 0.0, mean_b = 0.0, area = 0.0;
    for (uint32_t e = 0; e < h.element_count(); ++e) {
      if (!h.IsLeaf(e)) continue;
      worst_sum = std::max(worst_sum, std::abs(static_cast<double>(sums[e]) - 1.0));
      mean_off += static_cast<double>(h.Area(e)) * std::abs(static_cast<double>(sums[e]) - 1.0);
      const double b = static_cast<double>(solver.state().element_radiosity[e].x) / 10.0 - 1.0;
      worst_b = std::max(worst_b, std::abs(b));
      mean_b += static_cast<double>(h.Area(e)) * b, area += static_cast<double>(h.Area(e));
      if (level) {
        EXPECT_EQ(solver.coverage()[e], 1.f) << "leaf " << e << " of a closed cube";
      }
    }
    if (!level) {
      plain_worst = worst_b;
      EXPECT_LT(std::abs(mean_b / area), 5e-3);  // the delivery scale's
      EXPECT_GT(worst_b, 0.05);                  // the spread levelling removes
      continue;
    }
    // The rounds stop at a mean distance of 1e-4 from the targets (each a
    // face's mean, itself 1 within the links' errors); the worst leaf is
    // some 30x that.
    EXPECT_LT(mean_off / area, 5e-4);
    EXPECT_LT(worst_sum, 5e-3);
    EXPECT_LT(std::abs(mean_b / area), 2e-3);
    EXPECT_LT(worst_b, 5e-3) << "plain: " << plain_worst;  // issue 15: within 0.5% per leaf
  }
}

}  // namespace
}  // namespace hrad
