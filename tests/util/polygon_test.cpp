#include <array>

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

}  // namespace
}  // namespace hrad::geometry
