// Points drawn by solid angle (transport/solid_angle_sampling.h): on the
// polygon, with the density the estimator's weight assumes, so that the
// mean weight cos_r x solid angle / pi is the point form factor however
// near the polygon is.
#include "transport/solid_angle_sampling.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

#include "transport/form_factor.h"

namespace hrad::transport {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(SolidAngleSamplingTest, TheSolidAngleOfARectangleIsTheClosedForm) {
  // A rectangle a x b centred at distance d: 4 asin(ab / sqrt((a^2 + 4d^2)(b^2 + 4d^2))).
  for (auto [a, b, d] : std::vector<std::array<double, 3>>{{1, 1, 1}, {2, 0.5, 0.1}, {1, 3, 10}, {1, 1, 1e-3}}) {
    const glm::dvec3 x(0, 0, 0);
    const glm::dvec3 p0(-a / 2, -b / 2, d), p1(a / 2, -b / 2, d), p2(a / 2, b / 2, d), p3(-a / 2, b / 2, d);
    const std::array<glm::vec3, 4> rect = {glm::vec3(p0), glm::vec3(p1), glm::vec3(p2), glm::vec3(p3)};
    const double omega = SolidAngleSampler(x, rect).solid_angle();
    const double expected = 4.0 * std::asin(a * b / std::sqrt((a * a + 4 * d * d) * (b * b + 4 * d * d)));
    EXPECT_NEAR(omega, expected, 1e-6 * expected) << a << " " << b << " " << d;
  }
}

// The mean of cos_r x solid angle / pi over a stratified grid of (u1, u2)
// against the exact point form factor, and every point on the polygon.
void ExpectFormFactorMean(const glm::dvec3& x, const glm::dvec3& n, std::span<const glm::vec3> polygon,
                          double tolerance) {
  constexpr int kSide = 256;
  const SolidAngleSampler sampler(x, polygon);
  ASSERT_GT(sampler.solid_angle(), 0.0);
  double sum = 0.0;
  int drawn = 0;
  const glm::dvec3 p0(polygon[0]), p1(polygon[1]), p2(polygon[2]);
  const glm::dvec3 normal = glm::normalize(glm::cross(p1 - p0, p2 - p0));
  for (int i = 0; i < kSide; ++i) {
    for (int j = 0; j < kSide; ++j) {
      SolidAngleSample s;
      ASSERT_TRUE(sampler.Sample((i + 0.5) / kSide, (j + 0.5) / kSide, &s));
      ++drawn;
      // On the polygon's plane, along the direction, inside its corners.
      EXPECT_NEAR(glm::dot(s.point - p0, normal), 0.0, 1e-9);
      EXPECT_NEAR(glm::length(glm::normalize(s.point - x) - s.direction), 0.0, 1e-9);
      for (size_t k = 0; k < polygon.size(); ++k) {
        const glm::dvec3 a(polygon[k]), b(polygon[(k + 1) % polygon.size()]);
        EXPECT_GE(glm::dot(glm::cross(b - a, s.point - a), normal), -1e-9);
      }
      sum += std::max(0.0, glm::dot(n, s.direction)) * sampler.solid_angle() / kPi;
    }
  }
  const double exact = PointToPolygonFormFactor(x, n, polygon);
  EXPECT_NEAR(sum / drawn, exact, tolerance * exact) << x.x << " " << x.y << " " << x.z;
}

TEST(SolidAngleSamplingTest, TheMeanWeightIsThePointFormFactor) {
  // A wall 1 m square and a floor point 1 cm from its foot: the kernel
  // varies by four orders of magnitude over it.
  const std::array<glm::vec3, 4> wall = {glm::vec3(0, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, 1, 1), glm::vec3(0, 0, 1)};  // faces +x
  ExpectFormFactorMean({0.01, 0, 0.5}, {0, 1, 0}, wall, 2e-3);
  // Facing it from 0.2 m, off-centre; a triangle; a skewed quad from afar.
  ExpectFormFactorMean({0.2, 0.3, 0.9}, {-1, 0, 0}, wall, 2e-3);
  const std::array<glm::vec3, 3> tri = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(0.2f, 1, 0)};
  ExpectFormFactorMean({0.3, 0.3, 0.05}, {0, 0, 1}, tri, 2e-3);
  const std::array<glm::vec3, 4> skew = {glm::vec3(0, 0, 0), glm::vec3(2, 0, 0), glm::vec3(1.5f, 1, 0),
                                         glm::vec3(0.5f, 1.2f, 0)};
  ExpectFormFactorMean({0.1, -0.5, 3}, glm::normalize(glm::dvec3(0, 0.3, -1)), skew, 2e-3);
}

TEST(SolidAngleSamplingTest, NothingIsDrawnFromThePolygonsPlaneOrFromAfar) {
  const std::array<glm::vec3, 3> tri = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)};
  SolidAngleSample s;
  EXPECT_EQ(SolidAngleSampler({2, 2, 0}, tri).solid_angle(), 0.0);
  EXPECT_FALSE(SolidAngleSampler({2, 2, 0}, tri).Sample(0.5, 0.5, &s));
  EXPECT_EQ(SolidAngleSampler({0, 0, 1e3}, tri).solid_angle(), 0.0);  // 5e-7 sr
  EXPECT_GT(SolidAngleSampler({0, 0, 10}, tri).solid_angle(), 0.0);   // 5e-3 sr
  EXPECT_TRUE(SolidAngleSampler({0, 0, 10}, tri).Sample(0.5, 0.5, &s));
}

}  // namespace
}  // namespace hrad::transport
