#include <algorithm>
#include <array>
#include <cmath>

#include <gtest/gtest.h>

#include "geometry/polygon.h"

namespace hrad::geometry {
namespace {

TEST(PolygonTest, AreaAndNormalOfUnitSquareAndTriangle) {
  std::array<glm::vec3, 4> sq{glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(1, 1, 0), glm::vec3(0, 1, 0)};
  EXPECT_DOUBLE_EQ(Area(sq), 1.0);
  EXPECT_EQ(Normal(sq), glm::vec3(0, 0, 1));
  std::array<glm::vec3, 3> tri{glm::vec3(0, 0, 0), glm::vec3(0, 0, 2), glm::vec3(2, 0, 0)};
  EXPECT_DOUBLE_EQ(Area(tri), 2.0);
  EXPECT_EQ(Normal(tri), glm::vec3(0, 1, 0));
  EXPECT_EQ(Centroid(sq), glm::vec3(0.5f, 0.5f, 0.f));
}

TEST(PolygonTest, DegenerateHasZeroNormal) {
  std::array<glm::vec3, 3> line{glm::vec3(0, 0, 0), glm::vec3(1, 1, 1), glm::vec3(2, 2, 2)};
  EXPECT_EQ(Area(line), 0.0);
  EXPECT_EQ(Normal(line), glm::vec3(0.f));
}

TEST(PolygonTest, PlanarConvexQuadDetection) {
  std::array<glm::vec3, 4> sq{glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(1, 1, 0), glm::vec3(0, 1, 0)};
  EXPECT_TRUE(IsPlanarConvexQuad(sq));
  auto bent = sq;
  bent[2].z = 0.1f;  // 10% off the plane
  EXPECT_FALSE(IsPlanarConvexQuad(bent));
  auto dart = sq;
  dart[2] = glm::vec3(0.2f, 0.2f, 0.f);  // reflex corner
  EXPECT_FALSE(IsPlanarConvexQuad(dart));
  auto bowtie = sq;
  std::swap(bowtie[2], bowtie[3]);
  EXPECT_FALSE(IsPlanarConvexQuad(bowtie));
  auto collapsed = sq;
  collapsed[3] = collapsed[2];  // a triangle written as a quad
  EXPECT_FALSE(IsPlanarConvexQuad(collapsed));
}

// Far from the origin a float corner is off by up to half an ulp (about 1.5e-5
// at 300 m), more than 1e-4 of a small quad's diameter; the
// tolerance allows for that rounding but not for a genuine bend.
TEST(PolygonTest, PlanarQuadFarFromTheOriginIsStillAQuad) {
  const glm::dvec3 far(300.0, 3.0, 300.0);
  // A sphere's band cell (a hall's ball, r = 5 cm, 40 segments): an isosceles
  // trapezoid, tilted, about 8 mm across, exactly planar in double and then
  // rounded to float at (300, 3, 300).
  const glm::dvec3 u = glm::normalize(glm::dvec3(1.0, 0.3, -0.7));
  const glm::dvec3 v = glm::normalize(glm::cross(glm::dvec3(0.2, 1.0, 0.1), u));
  const glm::dvec3 local[4] = {-0.004 * u, 0.004 * u, 0.003 * u + 0.007 * v, -0.003 * u + 0.007 * v};
  std::array<glm::vec3, 4> small;
  for (int i = 0; i < 4; ++i) small[i] = glm::vec3(far + local[i]);
  // Rounding has moved a corner off the mean plane by more than 1e-4 of the
  // diameter (the tolerance without the rounding term)...
  const glm::dvec3 n = glm::normalize(AreaVector(small));
  const glm::dvec3 mid = 0.25 * (glm::dvec3(small[0]) + glm::dvec3(small[1]) + glm::dvec3(small[2]) +
                                 glm::dvec3(small[3]));
  double off = 0.0;
  for (const auto& p : small) off = std::max(off, std::abs(glm::dot(glm::dvec3(p) - mid, n)));
  EXPECT_GT(off, 1e-4 * glm::length(glm::dvec3(small[2]) - glm::dvec3(small[0])));
  // ... and it is still accepted.
  EXPECT_TRUE(IsPlanarConvexQuad(small));
  // The same corners near the origin, for comparison.
  std::array<glm::vec3, 4> near;
  for (int i = 0; i < 4; ++i) near[i] = glm::vec3(glm::dvec3(0.5, 0.5, 0.5) + local[i]);
  EXPECT_TRUE(IsPlanarConvexQuad(near));

  // A 0.5 m square there, one corner bent off the plane by 1% of its side
  // (5 mm, about 1.25 mm from the mean plane), is still refused.
  std::array<glm::vec3, 4> sq{glm::vec3(far), glm::vec3(far + glm::dvec3(0.5, 0, 0)),
                              glm::vec3(far + glm::dvec3(0.5, 0.5, 0)), glm::vec3(far + glm::dvec3(0, 0.5, 0))};
  EXPECT_TRUE(IsPlanarConvexQuad(sq));
  auto bent = sq;
  bent[2].z += 0.005f;
  EXPECT_FALSE(IsPlanarConvexQuad(bent));
  // And the small trapezoid with a corner 2 mm off its plane (a quarter of its size).
  auto small_bent = small;
  small_bent[2] += glm::vec3(0.002 * glm::normalize(glm::cross(u, v)));
  EXPECT_FALSE(IsPlanarConvexQuad(small_bent));
}

}  // namespace
}  // namespace hrad::geometry
