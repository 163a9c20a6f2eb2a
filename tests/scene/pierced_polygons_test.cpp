// CutPiercedPolygons: a polygon that passes through a wall is cut along the
// wall's plane; one that a box merely stands on, or that crosses a plane
// where little of its line is barred, is left whole.
#include "scene/pierced_polygons.h"

#include <array>
#include <span>

#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hrad/scene.h"

namespace hrad {
namespace {

constexpr double kTolerance = 1e-5;

Scene Empty() {
  Scene s;
  s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  s.AddMaterial({"blue", glm::vec3(0.2f, 0.3f, 0.7f), glm::vec3(0.f)});
  return s;
}

void Quad(Scene& s, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, uint32_t material = 0) {
  s.AddQuad(s.AddVertex(a), s.AddVertex(b), s.AddVertex(c), s.AddVertex(d), material);
}

// A horizontal square [x0, x1] x [z0, z1] at height y, facing up.
void Floor(Scene& s, float x0, float x1, float z0, float z1, float y, uint32_t material = 0) {
  Quad(s, {x0, y, z0}, {x0, y, z1}, {x1, y, z1}, {x1, y, z0}, material);
}

// A wall in the plane z = z, [x0, x1] x [y0, y1], facing -z (or +z).
void Wall(Scene& s, float x0, float x1, float y0, float y1, float z, bool towards_minus_z = true) {
  if (towards_minus_z) {
    Quad(s, {x0, y0, z}, {x0, y1, z}, {x1, y1, z}, {x1, y0, z});
  } else {
    Quad(s, {x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z});
  }
}

double TotalArea(const Scene& s) {
  double a = 0.0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const std::array<glm::vec3, 4> c = s.Corners(p);
    a += geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(s.VertexCount(p))));
  }
  return a;
}

// Polygons with corners beyond the plane z = z0 on both sides.
int Straddling(const Scene& s, float z0) {
  int n = 0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    bool before = false, after = false;
    for (const glm::vec3& c : s.Corners(p)) before |= c.z < z0 - 1e-4f, after |= c.z > z0 + 1e-4f;
    n += before && after ? 1 : 0;
  }
  return n;
}

TEST(PiercedPolygonsTest, AShelfThroughAWallIsCutAlongItAndTheWallAlongTheShelf) {
  Scene s = Empty();
  Wall(s, 0.2f, 1.8f, 0.f, 1.5f, 1.f);           // 1.6 m wide; the shelf bars 1 m of its line at y = 0.5
  Floor(s, 0.5f, 1.5f, 0.5f, 1.5f, 0.5f, 1);     // a blue shelf through it
  const double area = TotalArea(s);
  const PiercedPolygonReport r = CutPiercedPolygons(s, kTolerance);
  EXPECT_EQ(r.pierced, 2u);
  EXPECT_EQ(r.planes, 2u);
  EXPECT_EQ(r.pieces, 4u);
  EXPECT_EQ(s.polygon_count(), 4u);
  EXPECT_NEAR(TotalArea(s), area, 1e-5);
  EXPECT_EQ(Straddling(s, 1.f), 0);  // no piece of the shelf on both sides of the wall
  int blue = 0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    blue += s.polygon_material[p] == 1 ? 1 : 0;
    // No piece of the wall both above and below the shelf.
    bool above = false, below = false;
    for (const glm::vec3& c : s.Corners(p)) above |= c.y > 0.5001f, below |= c.y < 0.4999f;
    EXPECT_FALSE(above && below) << p;
  }
  EXPECT_EQ(blue, 2);  // the pieces keep their polygon's material
  // Done once, there is nothing left to cut.
  EXPECT_EQ(CutPiercedPolygons(s, kTolerance).pierced, 0u);
}

TEST(PiercedPolygonsTest, AFloorUnderAWallAcrossItIsCutAndTheWallIsNot) {
  Scene s = Empty();
  Floor(s, 0.f, 2.f, 0.f, 2.f, 0.f);
  Wall(s, 0.f, 2.f, 0.f, 1.5f, 1.f);   // stands on the floor, across all of it
  const PiercedPolygonReport r = CutPiercedPolygons(s, kTolerance);
  EXPECT_EQ(r.pierced, 1u);
  EXPECT_EQ(s.polygon_count(), 3u);
  EXPECT_EQ(Straddling(s, 1.f), 0);
  EXPECT_NEAR(TotalArea(s), 4.0 + 3.0, 1e-5);
}

TEST(PiercedPolygonsTest, ABoxOnAFloorAndAWallWithAWideDoorLeaveTheFloorWhole) {
  Scene s = Empty();
  Floor(s, 0.f, 4.f, 0.f, 4.f, 0.f);
  // A 0.5 m box standing on it: its sides bar an eighth of the floor's lines.
  const float x0 = 1.f, x1 = 1.5f, z0 = 1.f, z1 = 1.5f, h = 0.5f;
  Floor(s, x0, x1, z0, z1, h);
  Quad(s, {x0, 0, z0}, {x0, h, z0}, {x1, h, z0}, {x1, 0, z0});
  Quad(s, {x1, 0, z1}, {x1, h, z1}, {x0, h, z1}, {x0, 0, z1});
  Quad(s, {x0, 0, z1}, {x0, h, z1}, {x0, h, z0}, {x0, 0, z0});
  Quad(s, {x1, 0, z0}, {x1, h, z0}, {x1, h, z1}, {x1, 0, z1});
  // A two-sided wall over 1.2 m of the floor's 4 at z = 3 (a 2.8 m opening):
  // its two faces are one barrier, 30% of the line, not two.
  Wall(s, 0.f, 1.2f, 0.f, 2.f, 3.f, true);
  Wall(s, 0.f, 1.2f, 0.f, 2.f, 3.f, false);
  const size_t before = s.polygon_count();
  EXPECT_EQ(CutPiercedPolygons(s, kTolerance).pierced, 0u);
  EXPECT_EQ(s.polygon_count(), before);
  // The same wall over 2.4 m of it (60%) cuts it.
  Wall(s, 1.2f, 2.4f, 0.f, 2.f, 3.f, true);
  EXPECT_EQ(CutPiercedPolygons(s, kTolerance).pierced, 1u);
  EXPECT_EQ(Straddling(s, 3.f), 0);
}

TEST(PiercedPolygonsTest, APolygonBarelyOverTheWallIsNotCutIntoASliver) {
  Scene s = Empty();
  Floor(s, 0.f, 2.f, 0.f, 1.0005f, 0.f);  // passes the wall by 0.5 mm: 2.5e-4 of its area beyond it
  Wall(s, 0.f, 2.f, 0.f, 1.5f, 1.f);
  EXPECT_EQ(CutPiercedPolygons(s, kTolerance).pierced, 0u);
  EXPECT_EQ(s.polygon_count(), 2u);
}

}  // namespace
}  // namespace hrad
