// The stopping rule at reflectance 0.99 (issue 15): the light bounces about
// 100 times and the standard solver takes minutes to converge, so these
// are labelled slow. The shooting solver in the furnace at 0.99 is not
// here: its transfers gain energy there and it diverges (issue 15, item 2;
// EnergyGainIsMeasuredAgainstThePowerBound in tests/solver/stopping_test.cpp).
#include <cmath>

#include <gtest/gtest.h>

#include "tests/solver/bright_scenes.h"

namespace hrad {
namespace {

TEST(StoppingSlowTest, BrightRoomStandardSolver) {
  const testing::StopError r = testing::StopsNearConverged("room0.99", Algorithm::kHrc);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.error), 0.005);
}
TEST(StoppingSlowTest, BrightRoomShootingSolver) {
  const testing::StopError r = testing::StopsNearConverged("room0.99", Algorithm::kShoot);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.error), 0.005);
}
TEST(StoppingSlowTest, FurnaceStandardSolver) {
  const testing::StopError r = testing::StopsNearConverged("furnace0.99", Algorithm::kHrc);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.error), 0.005);
}

}  // namespace
}  // namespace hrad
