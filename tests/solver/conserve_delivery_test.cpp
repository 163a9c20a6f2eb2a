// No iteration delivers more light than it sends (SolverOptions::
// conserve_delivery, on by default; DeliveryScale and ShotDelivery in
// solver/solver_common.h): in closed bright scenes the transfers' estimates
// sum above what the emitters send and both solvers gained energy (furnace
// at 0.9: standard +5.7%, shooting +6.8%); with the scale the mean is that
// of the exact solution. Open scenes are solved exactly as without it.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "scene/procedural.h"
#include "tests/solver/bright_scenes.h"

namespace hrad {
namespace {

class ConservesTest : public ::testing::TestWithParam<testing::BrightCase> {};

// Measured (bench/convergence): furnace0.9 -0.06% / -0.11%, room0.95 -0.12%
// / -0.17% (standard / shooting). Off, the same cases are +5.7% / +6.8%
// (furnace) and +1.9% / +4.1% (room).
TEST_P(ConservesTest, TheMeanIsNotAboveTheExactOne) {
  const Scene scene = testing::MakeBrightScene(GetParam().scene);
  SolverOptions options;
  options.algorithm = GetParam().algorithm;
  const testing::MeanRadiosity on = testing::SolveMean(scene, options);
  options.conserve_delivery = false;
  const testing::MeanRadiosity off = testing::SolveMean(scene, options);
  const double exact = testing::ExactMeanRadiosity(scene);
  std::printf("%s: mean %+.2f%% (off: %+.2f%%), least scale %.4f\n", GetParam().scene, 100.0 * (on.mean / exact - 1.0),
              100.0 * (off.mean / exact - 1.0), on.stats.least_delivery_scale);
  EXPECT_GT(off.mean / exact - 1.0, 0.01);  // the gain the scale removes
  EXPECT_LT(on.mean / exact - 1.0, 0.005);
  EXPECT_GT(on.mean / exact - 1.0, -0.005);
  EXPECT_LT(on.stats.least_delivery_scale, 1.0);  // 0.992 to 0.9985: a small cut, as the bounces multiply it
  EXPECT_EQ(off.stats.least_delivery_scale, 1.0);
  EXPECT_EQ(on.stats.energy_gain, 0.0);
}

INSTANTIATE_TEST_SUITE_P(BrightScenes, ConservesTest,
                         ::testing::Values(testing::BrightCase{"furnace0.9", Algorithm::kHrc},
                                           testing::BrightCase{"furnace0.9", Algorithm::kShoot},
                                           testing::BrightCase{"room0.95", Algorithm::kHrc},
                                           testing::BrightCase{"room0.95", Algorithm::kShoot}),
                         testing::BrightCaseName);

// The Cornell box is open at its front: no iteration delivers more than it
// sent, and the solution is the one without the scale, bit for bit.
TEST(ConservesTest, AnOpenSceneIsSolvedAsWithoutIt) {
  const Scene scene = MakeCornellBox();
  for (Algorithm algorithm : {Algorithm::kHrc, Algorithm::kShoot}) {
    SolverOptions options;
    options.algorithm = algorithm;
    SolveStats on_stats, off_stats;
    auto on = Solve(scene, options, &on_stats);
    options.conserve_delivery = false;
    auto off = Solve(scene, options, &off_stats);
    ASSERT_TRUE(on.ok() && off.ok());
    EXPECT_EQ(on_stats.least_delivery_scale, 1.0);
    EXPECT_EQ(on_stats.iterations, off_stats.iterations);
    std::vector<glm::vec3> a, b;
    (*on)->ForEachLeaf([&](const LeafPatch& p) { a.push_back(p.radiosity); });
    (*off)->ForEachLeaf([&](const LeafPatch& p) { b.push_back(p.radiosity); });
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "leaf " << i;
  }
}

// The shooting solver's pay-back: a shot that delivered more than it sent
// is owed back by the next, so what was delivered over the solve is what
// was sent; the scale is predicted from the last shot's ratio, and a shot
// that delivered less is credited.
TEST(ShotDeliveryTest, WhatIsDeliveredInExcessIsPaidBack) {
  ShotDelivery d;
  const glm::dvec3 sent(10.0, 10.0, 0.0);
  d.Begin(sent);
  EXPECT_EQ(d.scale, glm::vec3(1.f));  // no ratio yet
  d.End(sent, {11.0, 9.0, 0.0});       // red delivered 10% too much, green 10% too little
  EXPECT_DOUBLE_EQ(d.owed.x, 1.0);
  EXPECT_DOUBLE_EQ(d.owed.y, -1.0);  // credited
  d.Begin({8.0, 8.0, 0.0});
  // Red: deliver 8 - 1 = 7 where the ratio 1.1 predicts 8.8.
  EXPECT_FLOAT_EQ(d.scale.x, static_cast<float>(7.0 / 8.8));
  EXPECT_EQ(d.scale.y, 1.f);
  EXPECT_EQ(d.scale.z, 1.f);  // nothing sent
  d.End({8.0, 8.0, 0.0}, {8.8, 7.2, 0.0});
  EXPECT_NEAR(d.owed.x, 0.0, 1e-6);
  EXPECT_NEAR(d.owed.y, -1.8, 1e-12);
  EXPECT_FLOAT_EQ(d.least, static_cast<float>(7.0 / 8.8));
  // A debt larger than half of what is sent is paid back no faster than
  // kLeastScale allows.
  d.owed.x = 100.0;
  d.Begin({8.0, 8.0, 0.0});
  EXPECT_EQ(d.scale.x, ShotDelivery::kLeastScale);
}

}  // namespace
}  // namespace hrad
