#include "util/angle.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "util/random.h"

namespace hrad {
namespace {

// Relative error against the 80-bit atan2l, which is exact to well past a
// double's precision.
double RelativeError(double y, double x) {
  const long double exact = std::atan2(static_cast<long double>(y), static_cast<long double>(x));
  const long double got = static_cast<long double>(AngleFromSinCos(y, x));
  return exact == 0.0L ? static_cast<double>(std::abs(got)) : static_cast<double>(std::abs(got - exact) / exact);
}

TEST(AngleTest, MatchesAtan2OverEveryOctantAndScale) {
  Rng rng(7);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    // Directions over the upper half plane, magnitudes over 1e-150..1e150.
    const double angle = std::numbers::pi * rng.UniformDouble();
    const double scale = std::pow(10.0, 300.0 * rng.UniformDouble() - 150.0);
    const double y = scale * std::sin(angle), x = scale * std::cos(angle);
    worst = std::max(worst, RelativeError(y, x));
  }
  EXPECT_LT(worst, 5e-16);
}

TEST(AngleTest, HoldsItsPrecisionAtTheEndsAndTheBranchPoints) {
  double worst = 0.0;
  // Tiny angles (an edge seen end on from afar) and angles near pi.
  for (double t = 1e-300; t < 1.0; t *= 1.7) {
    worst = std::max(worst, RelativeError(t, 1.0));
    worst = std::max(worst, RelativeError(t, -1.0));
    worst = std::max(worst, RelativeError(1.0, t));
    worst = std::max(worst, RelativeError(1.0, -t));
  }
  // Either side of the reductions' switches: tan(pi/8), 1 and tan(3 pi/8).
  for (double ratio : {std::tan(std::numbers::pi / 8), 1.0, std::tan(3 * std::numbers::pi / 8)}) {
    for (int k = -50; k <= 50; ++k) {
      const double y = ratio * (1.0 + k * std::numeric_limits<double>::epsilon());
      worst = std::max(worst, RelativeError(y, 1.0));
      worst = std::max(worst, RelativeError(y, -1.0));
    }
  }
  EXPECT_LT(worst, 5e-16);
  EXPECT_EQ(AngleFromSinCos(0.0, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(AngleFromSinCos(0.0, -2.0), std::numbers::pi);
  EXPECT_DOUBLE_EQ(AngleFromSinCos(3.0, 0.0), 0.5 * std::numbers::pi);
  EXPECT_DOUBLE_EQ(AngleFromSinCos(1.0, 1.0), 0.25 * std::numbers::pi);
}

TEST(AngleTest, ZeroAndNaNInputs) {
  EXPECT_EQ(AngleFromSinCos(0.0, 0.0), 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(AngleFromSinCos(nan, 1.0)));
  EXPECT_TRUE(std::isnan(AngleFromSinCos(1.0, nan)));
  EXPECT_TRUE(std::isnan(AngleFromSinCos(nan, nan)));
}

}  // namespace
}  // namespace hrad
