// The stopping rule at reflectance 0.99 (issue 15): the light bounces about
// 100 times and the standard solver takes minutes to converge, so these
// are labelled slow. The shooting solver in the furnace at 0.99 converges
// since no shot delivers more than it sends (SolverOptions::
// conserve_delivery); without that its transfers gain energy and it
// diverges (ARunawayPastThePowerBoundEndsAsDiverging in
// tests/solver/stopping_test.cpp).
#include <cmath>

#include <gtest/gtest.h>

#include "tests/solver/bright_scenes.h"

namespace hrad {
namespace {

class StopsNearConvergedSlowTest : public ::testing::TestWithParam<testing::BrightCase> {};

TEST_P(StopsNearConvergedSlowTest, WithinHalfAPercentAtTheDefaults) {
  const testing::StopError r = testing::StopsNearConverged(GetParam().scene, GetParam().algorithm);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.error), 0.005);
}

INSTANTIATE_TEST_SUITE_P(BrightScenes, StopsNearConvergedSlowTest,
                         ::testing::Values(testing::BrightCase{"room0.99", Algorithm::kHrc},
                                           testing::BrightCase{"room0.99", Algorithm::kShoot},
                                           testing::BrightCase{"furnace0.99", Algorithm::kHrc},
                                           testing::BrightCase{"furnace0.99", Algorithm::kShoot}),
                         testing::BrightCaseName);

}  // namespace
}  // namespace hrad
