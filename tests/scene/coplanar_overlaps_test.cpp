// ResolveCoplanarOverlaps: the larger of two polygons overlapping in one
// plane is cut around the smaller; everything else is left alone.
#include "scene/coplanar_overlaps.h"

#include <array>
#include <cmath>
#include <span>

#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hrad/scene.h"

namespace hrad {
namespace {

// A square of side `side` at (x, z) in the plane y = `y`, facing up (or down).
void AddSquare(Scene& s, float x, float z, float side, float y = 0.f, bool up = true, uint32_t material = 0) {
  const uint32_t a = s.AddVertex({x, y, z}), b = s.AddVertex({x, y, z + side}), c = s.AddVertex({x + side, y, z + side}),
                 d = s.AddVertex({x + side, y, z});
  if (up) {
    s.AddQuad(a, b, c, d, material);
  } else {
    s.AddQuad(d, c, b, a, material);
  }
}

Scene Empty() {
  Scene s;
  s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  s.AddMaterial({"blue", glm::vec3(0.2f, 0.3f, 0.7f), glm::vec3(0.f)});
  return s;
}

double Area(const Scene& s) {
  double a = 0.0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const std::array<glm::vec3, 4> c = s.Corners(p);
    a += geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(s.VertexCount(p))));
  }
  return a;
}

// How many polygons of `s` cover the point (x, z) of the plane y = 0 (from above).
int Covering(const Scene& s, float x, float z) {
  int n = 0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const std::array<glm::vec3, 4> c = s.Corners(p);
    const int k = s.VertexCount(p);
    bool inside = true;
    for (int i = 0; i < k && inside; ++i) {
      const glm::vec3 a = c[static_cast<size_t>(i)], b = c[static_cast<size_t>((i + 1) % k)];
      const float cross = (b.z - a.z) * (x - a.x) - (b.x - a.x) * (z - a.z);  // > 0: left of a -> b seen from above
      inside = cross >= -1e-6f;
    }
    n += inside ? 1 : 0;
  }
  return n;
}

TEST(CoplanarOverlapsTest, TheLargerIsCutAroundTheSmallerWhichStaysWhole) {
  Scene s = Empty();
  AddSquare(s, 0.f, 0.f, 2.f, 0.f, true, 0);    // a 2 m grey floor
  AddSquare(s, 1.5f, 0.5f, 1.f, 0.f, true, 1);  // a 1 m blue rug, half of it past the floor's edge
  const CoplanarOverlapReport r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.pairs, 1u);
  EXPECT_EQ(r.cut, 1u);
  EXPECT_GE(r.pieces, 1u);
  // The floor less the rug's half is grey, its pieces where the floor was
  // (first); the rug (now last) is whole and blue.
  const size_t last = s.polygon_count() - 1;
  EXPECT_EQ(s.polygon_material[last], 1u);
  EXPECT_NEAR(Area(s), 4.0 - 0.5 + 1.0, 1e-5);
  for (size_t p = 0; p < last; ++p) EXPECT_EQ(s.polygon_material[p], 0u);
  // Every point of the union is covered once.
  for (float x = 0.05f; x < 2.5f; x += 0.1f)
    for (float z = 0.05f; z < 2.f; z += 0.1f) {
      const bool in_floor = x < 2.f, in_rug = x > 1.5f && z > 0.5f && z < 1.5f;
      EXPECT_EQ(Covering(s, x, z), in_floor || in_rug ? 1 : 0) << x << " " << z;
    }
  // Done once, there is nothing left to do.
  EXPECT_EQ(ResolveCoplanarOverlaps(s, 1e-5).pairs, 0u);
}

TEST(CoplanarOverlapsTest, AHoleAroundAPolygonInsideAndADuplicateRemoved) {
  Scene s = Empty();
  AddSquare(s, 0.f, 0.f, 3.f);                   // floor
  AddSquare(s, 1.f, 1.f, 1.f, 0.f, true, 1);     // a rug in its middle
  AddSquare(s, 1.f, 1.f, 1.f, 0.f, true, 1);     // the rug again (a duplicate)
  const CoplanarOverlapReport r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.cut, 2u);  // the floor, and the later rug (cut away whole)
  EXPECT_NEAR(Area(s), 9.0, 1e-5);
  for (float x = 0.05f; x < 3.f; x += 0.1f)
    for (float z = 0.05f; z < 3.f; z += 0.1f) EXPECT_EQ(Covering(s, x, z), 1) << x << " " << z;
}

// Covers: a polygon just in front of another facing the same way.
TEST(CoplanarOverlapsTest, APolygonJustBehindACoverIsCutAroundIt) {
  // A 1 m rug 1 mm above a 2 m floor (a gap of 1e-3 of its size, past the
  // 1e-5 tolerance): the floor is cut around it, whatever their sizes.
  Scene s = Empty();
  AddSquare(s, 0.f, 0.f, 2.f, 0.f, true, 0);
  AddSquare(s, 0.5f, 0.5f, 1.f, 1e-3f, true, 1);
  CoplanarOverlapReport r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.pairs, 1u);
  EXPECT_EQ(r.covers, 1u);
  EXPECT_EQ(r.cut, 1u);
  EXPECT_EQ(r.cut_by_cover, 1u);
  EXPECT_NEAR(Area(s), 4.0, 1e-5);  // the floor's covered square left out
  for (float x = 0.05f; x < 2.f; x += 0.1f)
    for (float z = 0.05f; z < 2.f; z += 0.1f) EXPECT_EQ(Covering(s, x, z), 1) << x << " " << z;
  EXPECT_EQ(s.polygon_material[s.polygon_count() - 1], 1u);  // the rug, whole

  // A tile 1 mm under a larger mat is covered whole: removed. The one in
  // front is never cut, however large.
  s = Empty();
  AddSquare(s, 0.f, 0.f, 2.f, 1e-3f, true, 1);
  AddSquare(s, 0.5f, 0.5f, 1.f, 0.f, true, 0);
  r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.covers, 1u);
  ASSERT_EQ(s.polygon_count(), 1u);
  EXPECT_EQ(s.polygon_material[0], 1u);

  // A light 0.1 mm under a ceiling, both facing down (the published Cornell
  // box): the ceiling is cut. Under an emitter nothing is: what it emits
  // into the gap is part of its power.
  s = Empty();
  s.AddMaterial({"light", glm::vec3(0.8f), glm::vec3(10.f)});
  AddSquare(s, 0.f, 0.f, 2.f, 2.f, false, 0);
  AddSquare(s, 0.8f, 0.8f, 0.4f, 2.f - 1e-4f, false, 2);
  r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.covers, 1u);
  EXPECT_NEAR(Area(s), 4.0, 1e-5);
  s = Empty();
  s.AddMaterial({"light", glm::vec3(0.8f), glm::vec3(10.f)});
  AddSquare(s, 0.f, 0.f, 2.f, 0.f, true, 2);      // a lit floor
  AddSquare(s, 0.8f, 0.8f, 0.4f, 1e-3f, true, 0);  // a mat on it
  r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.pairs, 0u);
  EXPECT_EQ(s.polygon_count(), 2u);

  // Just past the reach (1e-2 of the covered part's size) is a layer, not a cover.
  s = Empty();
  AddSquare(s, 0.f, 0.f, 2.f, 0.f, true, 0);
  AddSquare(s, 0.5f, 0.5f, 1.f, 0.011f, true, 1);
  EXPECT_EQ(ResolveCoplanarOverlaps(s, 1e-5).pairs, 0u);
}

// Two planes within the reach are found whatever the quantisation's
// boundaries: heights swept through many of its steps.
TEST(CoplanarOverlapsTest, CoversAreFoundAcrossTheSearchStepBoundaries) {
  for (int k = 0; k < 200; ++k) {
    const float y = 0.37f + 1.7e-3f * static_cast<float>(k);
    Scene s = Empty();
    AddSquare(s, 0.f, 0.f, 2.f, y, true, 0);
    AddSquare(s, 0.5f, 0.5f, 1.f, y + 2e-3f, true, 1);
    EXPECT_EQ(ResolveCoplanarOverlaps(s, 1e-5).covers, 1u) << "floor at " << y;
  }
}

TEST(CoplanarOverlapsTest, NeighboursTwinsAndLayersAreLeftAlone) {
  Scene s = Empty();
  AddSquare(s, 0.f, 0.f, 1.f);                   // two tiles sharing an edge
  AddSquare(s, 1.f, 0.f, 1.f);
  AddSquare(s, 0.f, 0.f, 1.f, 0.f, false);       // a back-to-back twin (two-sided surface)
  AddSquare(s, 0.2f, 0.2f, 0.5f, 0.02f);         // a layer 2 cm above: no cover (4% of its size)
  AddSquare(s, 0.5f, 0.5f, 1.f, 2.f, true);      // and one far above
  const Scene before = s;
  const CoplanarOverlapReport r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.pairs, 0u);
  EXPECT_EQ(s.polygons, before.polygons);
  EXPECT_EQ(s.positions.size(), before.positions.size());
}

TEST(CoplanarOverlapsTest, AFloorOfTilesIsNoOverlapAndNoPolygonOverlapsItself) {
  // 60 x 60 tiles sharing edges, big ones spanning many cells of the
  // search grid beside them: a key shared by two cells once paired a
  // polygon with itself and removed it as its own duplicate (CH lost 2).
  Scene s = Empty();
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) AddSquare(s, 0.1f * static_cast<float>(i), 0.1f * static_cast<float>(j), 0.1f);
  for (int k = 0; k < 8; ++k) AddSquare(s, 6.f + 5.f * static_cast<float>(k), 0.f, 5.f);
  const size_t before = s.polygon_count();
  const CoplanarOverlapReport r = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(r.pairs, 0u);
  EXPECT_EQ(s.polygon_count(), before);
  // A rug a little smaller than a tile, across four of them, cuts each.
  AddSquare(s, 0.155f, 0.155f, 0.09f, 0.f, true, 1);
  const double area = Area(s) - 0.09 * 0.09;
  const CoplanarOverlapReport rug = ResolveCoplanarOverlaps(s, 1e-5);
  EXPECT_EQ(rug.pairs, 4u);
  EXPECT_EQ(rug.cut, 4u);
  EXPECT_NEAR(Area(s), area, 1e-4);
  EXPECT_EQ(Covering(s, 0.2f, 0.2f), 1);
  EXPECT_EQ(Covering(s, 0.12f, 0.12f), 1);
}

TEST(CoplanarOverlapsTest, ValidateSceneCutsAndSaysSo) {
  Scene s = Empty();
  AddSquare(s, 0.f, 0.f, 2.f);
  AddSquare(s, 1.5f, 0.5f, 1.f, 0.f, true, 1);
  ValidationReport report;
  ASSERT_TRUE(ValidateScene(s, "rug.glb", &report).ok());
  EXPECT_EQ(report.cut_coplanar_overlaps, 1u);
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_NE(report.warnings.back().find("rug.glb"), std::string::npos);
  EXPECT_NE(report.warnings.back().find("overlap in one plane"), std::string::npos);
}

}  // namespace
}  // namespace hrad
