// The stopping rule at reflectance 0.99 (issue 15): the light bounces about
// 100 times and the standard solver takes minutes to converge, so these
// are labelled slow. The shooting solver in the furnace at 0.99 is not
// here: its transfers gain energy there and it diverges (issue 15, item 2;
// EnergyGainIsMeasuredAgainstThePowerBound in tests/solver/stopping_test.cpp).
#include <gtest/gtest.h>

#include "tests/solver/bright_scenes.h"

namespace hrad {
namespace {

TEST(StoppingSlowTest, BrightRoomStandardSolver) { testing::ExpectStopsNearConverged("room0.99", Algorithm::kHrc, 0.005); }
TEST(StoppingSlowTest, BrightRoomShootingSolver) { testing::ExpectStopsNearConverged("room0.99", Algorithm::kShoot, 0.005); }
TEST(StoppingSlowTest, FurnaceStandardSolver) {
  testing::ExpectStopsNearConverged("furnace0.99", Algorithm::kHrc, 0.005);
}

}  // namespace
}  // namespace hrad
