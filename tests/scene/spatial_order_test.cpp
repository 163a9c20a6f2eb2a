#include "scene/spatial_order.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <tuple>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

namespace hrad {
namespace {

// An n x n grid of unit quads in the plane y = 0, polygon i with material i
// % 3, its polygons in a random order when `seed` >= 0.
Scene Grid(int n, int seed) {
  Scene s;
  s.materials.resize(3);
  for (int z = 0; z <= n; ++z)
    for (int x = 0; x <= n; ++x) s.positions.push_back({static_cast<float>(x), 0.f, static_cast<float>(z)});
  auto at = [n](int x, int z) { return static_cast<uint32_t>(z * (n + 1) + x); };
  for (int z = 0; z < n; ++z)
    for (int x = 0; x < n; ++x) {
      s.polygons.push_back({at(x, z), at(x, z + 1), at(x + 1, z + 1), at(x + 1, z)});
      s.polygon_material.push_back(static_cast<uint32_t>(s.polygons.size() % 3));
    }
  if (seed >= 0) {
    std::vector<size_t> order(s.polygons.size());
    std::iota(order.begin(), order.end(), size_t{0});
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::shuffle(order.begin(), order.end(), rng);
    Scene t = s;
    for (size_t k = 0; k < order.size(); ++k) {
      t.polygons[k] = s.polygons[order[k]];
      t.polygon_material[k] = s.polygon_material[order[k]];
    }
    s = t;
  }
  return s;
}

glm::vec3 Centre(const Scene& s, size_t p) {
  glm::vec3 c(0.f);
  for (int k = 0; k < 4; ++k) c += s.positions[s.polygons[p][static_cast<size_t>(k)]];
  return 0.25f * c;
}

// Mean distance between the centres of polygons 1024 ids apart or less,
// over blocks of 64 consecutive ids: what one texture chunk spans.
double BlockSpread(const Scene& s) {
  double sum = 0.0;
  size_t count = 0;
  for (size_t b = 0; b + 64 <= s.polygon_count(); b += 64)
    for (size_t p = b + 1; p < b + 64; ++p, ++count)
      sum += static_cast<double>(glm::length(Centre(s, p) - Centre(s, b)));
  return sum / static_cast<double>(count);
}

std::vector<std::tuple<PolygonIndices, uint32_t>> Sorted(const Scene& s) {
  std::vector<std::tuple<PolygonIndices, uint32_t>> v;
  for (size_t p = 0; p < s.polygon_count(); ++p) v.emplace_back(s.polygons[p], s.polygon_material[p]);
  std::sort(v.begin(), v.end());
  return v;
}

TEST(SpatialOrderTest, RenumbersAShuffledSceneIntoNeighbourhoods) {
  Scene s = Grid(64, 7);
  const Scene shuffled = s;
  OrderPolygonsSpatially(s);
  // The same polygons with the same materials, the positions untouched.
  EXPECT_EQ(Sorted(s), Sorted(shuffled));
  EXPECT_EQ(s.positions, shuffled.positions);
  // 64 consecutive ids: an 8 x 8 block of the median splits (spread about
  // 4.6), against a random sample of the 64 x 64 grid (about 30).
  EXPECT_GT(BlockSpread(shuffled), 20.0);
  EXPECT_LT(BlockSpread(s), 6.0);
}

TEST(SpatialOrderTest, IsDeterministicAndIdempotent) {
  Scene a = Grid(16, 3), b = Grid(16, 3);
  OrderPolygonsSpatially(a);
  OrderPolygonsSpatially(b);
  EXPECT_EQ(a.polygons, b.polygons);
  Scene again = a;
  OrderPolygonsSpatially(again);
  EXPECT_EQ(again.polygons, a.polygons);
  EXPECT_EQ(again.polygon_material, a.polygon_material);
}

TEST(SpatialOrderTest, FollowsTheMedianSplits) {
  // 2 x 2 grid, whatever the input order: split along x first (x and z
  // tie; x wins, as in the hierarchy's build), then each half along z.
  Scene s = Grid(2, 11);
  OrderPolygonsSpatially(s);
  const glm::vec3 expected[4] = {{0.5f, 0.f, 0.5f}, {0.5f, 0.f, 1.5f}, {1.5f, 0.f, 0.5f}, {1.5f, 0.f, 1.5f}};
  for (size_t p = 0; p < 4; ++p) EXPECT_EQ(Centre(s, p), expected[p]) << p;
}

TEST(SpatialOrderTest, LeavesTinyScenesAlone) {
  Scene one = Grid(1, -1);
  const Scene before = one;
  OrderPolygonsSpatially(one);
  EXPECT_EQ(one.polygons, before.polygons);
  Scene empty;
  OrderPolygonsSpatially(empty);
  EXPECT_EQ(empty.polygon_count(), 0u);
}

}  // namespace
}  // namespace hrad
