// Hemisphere coverage (transport/hemisphere_coverage.h) against analytic
// form factors: T is what a polygon's point form factors to the fronts it
// sees sum to.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "scene/procedural.h"
#include "transport/hemisphere_coverage.h"
#include "util/parallel.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

// A unit floor (facing +y) and a unit square one metre above it, facing
// down (`facing_floor`) or up.
Scene TwoSquares(bool facing_floor) {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    s.AddQuad(s.AddVertex(a), s.AddVertex(b), s.AddVertex(c), s.AddVertex(d), m);
  };
  quad({0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0});  // +y
  if (facing_floor) {
    quad({0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1});  // -y
  } else {
    quad({0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0});  // +y
  }
  return s;
}

std::vector<float> Coverage(const Scene& scene, uint32_t rays) {
  auto visibility = Visibility::Build(scene);
  EXPECT_TRUE(visibility.ok());
  Hierarchy h(scene);
  std::vector<uint32_t> polygons(scene.polygon_count());
  for (uint32_t p = 0; p < polygons.size(); ++p) polygons[p] = p;
  std::vector<float> t(polygons.size());
  const uint64_t cast =
      EstimateCoverage(h, **visibility, polygons, t, ThreadPool::Default(), {.first_rays = rays, .more_rays = 0});
  EXPECT_EQ(cast, uint64_t{rays} * polygons.size());
  return t;
}

TEST(HemisphereCoverageTest, ParallelSquaresSeeTheirFormFactor) {
  // Unit squares one apart: F = 0.19982 (Howell's catalogue, C-11). 4,096
  // stratified rays: the binomial spread is 0.006, stratification less.
  const std::vector<float> t = Coverage(TwoSquares(true), 4096);
  EXPECT_NEAR(t[0], 0.1998, 0.02);
  EXPECT_NEAR(t[1], 0.1998, 0.02);
}

TEST(HemisphereCoverageTest, BacksAndEscapesAreNotCovered) {
  const std::vector<float> t = Coverage(TwoSquares(false), 1024);
  EXPECT_EQ(t[0], 0.f);  // it sees only the upper square's back
  EXPECT_EQ(t[1], 0.f);  // nothing above it
}

TEST(HemisphereCoverageTest, AClosedCubeIsCoveredEverywhere) {
  const std::vector<float> t = Coverage(MakeFurnace(0.5f, 1.f), 256);
  for (float x : t) EXPECT_EQ(x, 1.f);
}

// The adaptive form: a closed element stops after its first rays; an open
// one gets the rest, and the estimate is over all of them.
TEST(HemisphereCoverageTest, MoreRaysOnlyWhereSomeEscape) {
  const Scene scene = TwoSquares(true);
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  Hierarchy h(scene);
  std::vector<uint32_t> one{0};
  std::vector<float> t(1);
  EXPECT_EQ(EstimateCoverage(h, **visibility, one, t, ThreadPool::Default(), {.first_rays = 16, .more_rays = 48}), 64u);
  Scene cube = MakeFurnace(0.5f, 1.f);
  auto cube_vis = Visibility::Build(cube);
  ASSERT_TRUE(cube_vis.ok());
  Hierarchy hc(cube);
  EXPECT_EQ(EstimateCoverage(hc, **cube_vis, one, t, ThreadPool::Default(), {.first_rays = 16, .more_rays = 48}), 16u);
  EXPECT_EQ(t[0], 1.f);
}

}  // namespace
}  // namespace hrad
