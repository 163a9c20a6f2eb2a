// The stopping rule at the defaults (issue 15): in closed bright scenes,
// where the light bounces 1 / (1 - rho) times, both solvers stop with the
// mean radiosity within 0.5% of the converged result on the same options.
// The stopping test on the largest change relative to the largest
// radiosity stopped the standard solver 5.5% short in the room at 0.95 and
// 18% short at 0.99. The cases at 0.99 take minutes: tests/solver/slow/.
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "scene/procedural.h"
#include "solver/solver_common.h"
#include "tests/solver/bright_scenes.h"

namespace hrad {
namespace {

class StopsNearConvergedTest : public ::testing::TestWithParam<testing::BrightCase> {};

TEST_P(StopsNearConvergedTest, WithinHalfAPercentAtTheDefaults) {
  const testing::StopError r = testing::StopsNearConverged(GetParam().scene, GetParam().algorithm);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.error), 0.005);
}

INSTANTIATE_TEST_SUITE_P(BrightScenes, StopsNearConvergedTest,
                         ::testing::Values(testing::BrightCase{"room0.95", Algorithm::kHrc},
                                           testing::BrightCase{"room0.95", Algorithm::kShoot},
                                           testing::BrightCase{"furnace0.9", Algorithm::kHrc},
                                           testing::BrightCase{"furnace0.9", Algorithm::kShoot}),
                         testing::BrightCaseName);

// The power bound (EnergyFigures::bound_excess): in the furnace, closed and of one
// reflectance, the sum of area x B meets it exactly, so the excess is the
// mean's error against E / (1 - rho); an open scene stays below it. The
// transfers gain energy in the furnace where nothing scales what they
// deliver (SolverOptions::conserve_delivery off; on, the gain is 0:
// tests/solver/conserve_delivery_test.cpp). The shooting solver's at 0.99:
// each shot returns about 0.995 of the last where the reflectance allows
// 0.99, and after 200 iterations it already holds more light than the
// furnace can (after 2,000, 3.8 times as much).
TEST(StoppingTest, EnergyGainIsMeasuredAgainstThePowerBound) {
  SolverOptions unscaled;
  unscaled.conserve_delivery = false;
  {
    const Scene furnace = testing::MakeBrightScene("furnace0.9");
    const testing::MeanRadiosity r = testing::SolveMean(furnace, unscaled);
    EXPECT_NEAR(r.stats.energy_gain, r.mean / testing::ExactMeanRadiosity(furnace) - 1.0, 1e-4);
    EXPECT_GT(r.stats.energy_gain, 0.0);  // plain HRC: 5.7% (doc/solver.md)
  }
  EXPECT_EQ(testing::SolveMean(MakeCornellBox(), unscaled).stats.energy_gain, 0.0);
  // What the surfaces absorb against what they emit: all of it in the
  // closed furnace (at the defaults, which deliver no more than is sent),
  // a part in the open Cornell box (its front lets light out).
  EXPECT_NEAR(testing::SolveMean(testing::MakeBrightScene("furnace0.9"), SolverOptions{}).stats.absorbed_fraction, 1.0,
              0.01);
  const double open_box = testing::SolveMean(MakeCornellBox(), SolverOptions{}).stats.absorbed_fraction;
  EXPECT_GT(open_box, 0.3);
  EXPECT_LT(open_box, 0.9);
  SolverOptions options = unscaled;
  options.algorithm = Algorithm::kShoot;
  options.max_iterations = 200;
  const testing::MeanRadiosity r = testing::SolveMean(testing::MakeBrightScene("furnace0.99"), options);
  EXPECT_GT(r.stats.energy_gain, 0.02);
  EXPECT_FALSE(r.stats.converged);
  EXPECT_FALSE(r.stats.diverged);  // its shots still fall, by too little
  std::printf("shooting, furnace at 0.99, 200 iterations: %.1f%% over the bound\n", 100.0 * r.stats.energy_gain);
}

// A solve that holds half again the light any scene can is ended as
// diverging (NoteRunaway), not run on to the iteration limit: the shooting
// solver in the furnace at 0.99, with nothing to scale what its shots
// deliver, passes the bound by half after about 210 iterations (and would
// hold 4.9 times the furnace's light after 2,000). With the scale (the
// default) it converges: tests/solver/slow/.
TEST(StoppingTest, ARunawayPastThePowerBoundEndsAsDiverging) {
  SolverOptions options;
  options.algorithm = Algorithm::kShoot;
  options.conserve_delivery = false;
  const testing::MeanRadiosity r = testing::SolveMean(testing::MakeBrightScene("furnace0.99"), options);
  EXPECT_TRUE(r.stats.diverged);
  EXPECT_FALSE(r.stats.converged);
  EXPECT_LT(r.stats.iterations, 400);
  // Stopped just past the line: one shot adds about 0.4% of the bound.
  EXPECT_GT(r.stats.energy_gain, kRunawayFactor - 1.0 - 0.02);
  EXPECT_LT(r.stats.energy_gain, kRunawayFactor - 1.0 + 0.05);
  // A scene far from the bound is not touched.
  const SolveStats cornell = testing::SolveMean(MakeCornellBox(), options).stats;
  EXPECT_TRUE(cornell.converged);
  EXPECT_FALSE(cornell.diverged);
}

// The power bound itself: the furnace's is its emitted power / (1 - rho);
// a channel that emits with reflectance 1 has none.
TEST(StoppingTest, EnergyBoundPower) {
  const Scene furnace = testing::MakeBrightScene("furnace0.9");
  double emitted = 0.0;
  for (size_t p = 0; p < furnace.polygon_count(); ++p) {
    const auto c = furnace.Corners(p);
    const glm::vec3 e1 = c[1] - c[0], e2 = c[3] - c[0];
    emitted += static_cast<double>(glm::length(glm::cross(e1, e2)) * furnace.MaterialOf(p).emission.x);
  }
  EXPECT_NEAR(EnergyBoundPower(furnace) / (emitted / (1.0 - 0.9)), 1.0, 1e-5);
  Scene white = furnace;
  for (Material& m : white.materials) m.reflectance = glm::vec3(1.f);
  EXPECT_EQ(EnergyBoundPower(white), HUGE_VAL);
}

// The estimate itself: changes falling by r each iteration leave
// change r / (1 - r) to come, measured from the larger of the last two ratios.
TEST(RemainingChangeTest, ContinuesTheChangesAsAGeometricSeries) {
  RunProgress run;
  EXPECT_EQ(RemainingChange(run, 8.0), HUGE_VAL);  // no ratio yet
  EXPECT_EQ(RemainingChange(run, 4.0), HUGE_VAL);  // one ratio: not trusted alone
  EXPECT_DOUBLE_EQ(RemainingChange(run, 2.0), 2.0);  // r = 0.5: 2 x 0.5 / 0.5
  // A low ratio after a higher one (a refinement between): the higher one counts.
  EXPECT_DOUBLE_EQ(RemainingChange(run, 0.2), 0.2);  // ratios 0.5, 0.1: r = 0.5
  EXPECT_NEAR(RemainingChange(run, 0.18), 0.18 * 0.9 / 0.1, 1e-12);  // ratios 0.1, 0.9: r = 0.9
  EXPECT_EQ(run.rising, 0);
  // Changes that do not fall leave an unbounded remainder, and are counted.
  EXPECT_EQ(RemainingChange(run, 0.2), HUGE_VAL);
  EXPECT_EQ(run.rising, 1);
}

// Ten ratios of at least 1 in a row make a solve diverging; one below
// resets the count.
TEST(RemainingChangeTest, CountsChangesThatDoNotFall) {
  RunProgress run;
  double change = 1.0;
  RemainingChange(run, change);
  for (int i = 0; i < kDivergingAfter - 1; ++i) RemainingChange(run, change *= 1.01);
  EXPECT_FALSE(Diverging(run));
  RemainingChange(run, change *= 0.99);
  EXPECT_EQ(run.rising, 0);
  for (int i = 0; i < kDivergingAfter; ++i) RemainingChange(run, change *= 1.0);
  EXPECT_TRUE(Diverging(run));
}

}  // namespace
}  // namespace hrad
