#include "reference/path_tracer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "scene/procedural.h"
#include "util/parallel.h"

namespace hrad {
namespace {

using glm::vec3;

std::unique_ptr<Visibility> BuildVisibility(const Scene& scene) {
  auto v = Visibility::Build(scene);
  EXPECT_TRUE(v.ok()) << v.status().message();
  return v.ok() ? std::move(v).value() : nullptr;
}

std::vector<vec3> Corners(const Scene& s, uint32_t p) {
  std::vector<vec3> c;
  for (int i = 0; i < s.VertexCount(p); ++i) c.push_back(s.positions[s.polygons[p][static_cast<size_t>(i)]]);
  return c;
}

// Every face's centre and a point 60% of the way from it to the face's first
// corner, so points near edges (where next-event geometry terms peak) are in.
std::vector<ReferencePoint> FurnacePoints(const Scene& s) {
  std::vector<ReferencePoint> points;
  for (uint32_t p = 0; p < s.polygon_count(); ++p) {
    const auto c = Corners(s, p);
    const vec3 centre = geometry::Centroid(c);
    points.push_back({p, centre});
    points.push_back({p, centre + 0.6f * (c[0] - centre)});
  }
  return points;
}

class FurnaceTest : public ::testing::TestWithParam<float> {};

TEST_P(FurnaceTest, MatchesEOverOneMinusRho) {
  const float rho = GetParam();
  Scene s = MakeFurnace(rho, 1.f);
  auto vis = BuildVisibility(s);
  ASSERT_TRUE(vis);
  ReferenceOptions options;
  options.paths_per_point = 8192;
  const auto points = FurnacePoints(s);
  const auto estimates = EstimateRadiosityBatch(s, *vis, points, options);
  const float expected = 1.f / (1.f - rho);
  for (size_t i = 0; i < points.size(); ++i) {
    const RadiosityEstimate& e = estimates[i];
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(e.mean[c], expected, 3.f * e.standard_error[c]) << "point " << i << " channel " << c;
      EXPECT_LT(e.standard_error[c], 0.01f * expected) << "point " << i;
    }
    RecordProperty("point" + std::to_string(i), std::to_string(e.mean.x) + " +- " + std::to_string(e.standard_error.x));
  }
}

INSTANTIATE_TEST_SUITE_P(Reflectances, FurnaceTest, ::testing::Values(0.5f, 0.8f));

// Form factor from a differential area at distance h below the centre of a
// parallel square of side 2a: four corner rectangles a x a, each
// (1 / 2pi) [X/sqrt(X^2+h^2) atan(Y/sqrt(X^2+h^2)) + (X <-> Y)], X = Y = a.
double CoaxialSquareFormFactor(double a, double h) {
  const double s = a / std::sqrt(a * a + h * h);
  return 4.0 / std::numbers::pi * s * std::atan(s);
}

// The same by the midpoint rule on the kernel cos cos / (pi r^2) =
// h^2 / (pi r^4), for a receiver at (px, pz) below the square [-a, a]^2.
double GridFormFactor(double a, double h, double px, double pz, int n) {
  const double step = 2.0 * a / n;
  double sum = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = -a + (i + 0.5) * step - px, z = -a + (j + 0.5) * step - pz;
      const double r2 = x * x + z * z + h * h;
      sum += h * h / (std::numbers::pi * r2 * r2);
    }
  return sum * step * step;
}

// A 1 x 1 light (E = pi, reflectance 0) facing down at height 1 over a 20 x 20
// floor (reflectance 0.5, black emission). The floor sees only the light, so
// H = E * F exactly and B = rho * E * F.
struct SquareLight {
  Scene scene;
  uint32_t floor = 0;
  static constexpr float kE = std::numbers::pi_v<float>;
  static constexpr float kRho = 0.5f;
  SquareLight() {
    const uint32_t floor_mat = scene.AddMaterial({"floor", vec3(kRho), vec3(0.f)});
    const uint32_t light_mat = scene.AddMaterial({"light", vec3(0.f), vec3(kE)});
    const float f = 10.f;
    scene.AddQuad(scene.AddVertex({-f, 0, -f}), scene.AddVertex({-f, 0, f}), scene.AddVertex({f, 0, f}),
                  scene.AddVertex({f, 0, -f}), floor_mat);
    const float a = 0.5f;
    scene.AddQuad(scene.AddVertex({-a, 1, -a}), scene.AddVertex({a, 1, -a}), scene.AddVertex({a, 1, a}),
                  scene.AddVertex({-a, 1, a}), light_mat);
  }
};

TEST(SquareLightTest, FormFactorClosedFormMatchesGrid) {
  const double closed = CoaxialSquareFormFactor(0.5, 1.0);
  const double grid = GridFormFactor(0.5, 1.0, 0.0, 0.0, 1000);
  EXPECT_NEAR(closed, grid, 1e-6 * closed);
  EXPECT_NEAR(closed, 0.2394, 1e-4);  // (4/pi) s atan s, s = 1/sqrt(5)
}

// With and without multiple importance sampling: here the receiver never
// nears the light, so next-event estimation alone is well behaved too.
class SquareLightMisTest : public ::testing::TestWithParam<bool> {};

TEST_P(SquareLightMisTest, DirectIrradianceMatchesFormFactor) {
  SquareLight l;
  ASSERT_EQ(geometry::Normal(Corners(l.scene, 0)), vec3(0, 1, 0));
  ASSERT_EQ(geometry::Normal(Corners(l.scene, 1)), vec3(0, -1, 0));
  auto vis = BuildVisibility(l.scene);
  ASSERT_TRUE(vis);
  ReferenceOptions options;
  options.paths_per_point = 4096;
  options.multiple_importance = GetParam();
  // Below the centre (closed form) and off-axis, partly outside the light's
  // footprint (grid only).
  const std::vector<ReferencePoint> points = {{l.floor, vec3(0, 0, 0)}, {l.floor, vec3(0.8f, 0, -0.3f)}};
  const double f_centre = CoaxialSquareFormFactor(0.5, 1.0);
  const double f_off = GridFormFactor(0.5, 1.0, 0.8, -0.3, 1000);
  const auto est = EstimateRadiosityBatch(l.scene, *vis, points, options);
  const double rho_e = static_cast<double>(SquareLight::kRho) * static_cast<double>(SquareLight::kE);
  const double expected[2] = {rho_e * f_centre, rho_e * f_off};
  for (size_t i = 0; i < 2; ++i)
    for (int c = 0; c < 3; ++c) {
      const double mean = static_cast<double>(est[i].mean[c]);
      const double se = static_cast<double>(est[i].standard_error[c]);
      EXPECT_NEAR(mean, expected[i], 3.0 * se) << "point " << i;
      EXPECT_GT(se, 0.0);
      EXPECT_LT(se, 0.01 * expected[i]);
      RecordProperty("square" + std::to_string(i), std::to_string(mean) + " +- " + std::to_string(se) +
                                                       " vs " + std::to_string(expected[i]));
    }
}

INSTANTIATE_TEST_SUITE_P(Mis, SquareLightMisTest, ::testing::Bool());

bool SameBits(const std::vector<RadiosityEstimate>& a, const std::vector<RadiosityEstimate>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i].mean, &b[i].mean, sizeof(vec3)) != 0 ||
        std::memcmp(&a[i].standard_error, &b[i].standard_error, sizeof(vec3)) != 0)
      return false;
  return true;
}

TEST(DeterminismTest, SameSeedSameNumbersAnyThreadCount) {
  Scene s = MakeCornellBox();
  auto vis = BuildVisibility(s);
  ASSERT_TRUE(vis);
  std::vector<ReferencePoint> points;
  for (uint32_t p = 0; p < s.polygon_count(); ++p) points.push_back({p, geometry::Centroid(Corners(s, p))});
  ReferenceOptions options;
  options.paths_per_point = 64;
  options.seed = 7;

  ThreadPool one(1), three(3);
  const auto a = EstimateRadiosityBatch(s, *vis, points, options, &one);
  const auto b = EstimateRadiosityBatch(s, *vis, points, options, &three);
  const auto c = EstimateRadiosityBatch(s, *vis, points, options, &three);
  EXPECT_TRUE(SameBits(a, b));
  EXPECT_TRUE(SameBits(b, c));
  // The single-point form with the same index gives the batch's number.
  const size_t k = points.size() / 2;
  const auto single = EstimateRadiosity(s, *vis, points[k].polygon, points[k].point, options, k);
  EXPECT_TRUE(SameBits({single}, {a[k]}));

  options.seed = 8;
  const auto d = EstimateRadiosityBatch(s, *vis, points, options, &three);
  EXPECT_FALSE(SameBits(a, d));
  // Something in the box is lit (the estimate is not trivially zero).
  double total = 0.0;
  for (const auto& e : a) total += static_cast<double>(e.mean.x);
  EXPECT_GT(total, 0.0);
}

}  // namespace
}  // namespace hrad
