#include <cmath>

#include <gtest/gtest.h>

#include "hrad/scene.h"

namespace hrad {
namespace {

// A unit quad and a triangle standing on its edge a-b, one grey material.
// (The triangle was once (a, b, c), half of the quad: an overlap in one
// plane, which ValidateScene now cuts.)
Scene TwoPolygons() {
  Scene s;
  uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  uint32_t a = s.AddVertex({0, 0, 0}), b = s.AddVertex({1, 0, 0}), c = s.AddVertex({1, 1, 0}),
           d = s.AddVertex({0, 1, 0}), e = s.AddVertex({0, 0, 1});
  s.AddQuad(a, b, c, d, m);
  s.AddTriangle(a, b, e, m);
  return s;
}

bool Contains(const Status& st, const std::string& text) { return st.message().find(text) != std::string::npos; }

TEST(ValidateSceneTest, AcceptsCleanScene) {
  Scene s = TwoPolygons();
  ValidationReport rep;
  ASSERT_TRUE(ValidateScene(s, "x.glb", &rep).ok());
  EXPECT_EQ(s.polygon_count(), 2u);
  EXPECT_TRUE(rep.warnings.empty());
}

TEST(ValidateSceneTest, RefusesNonFiniteCoordinate) {
  Scene s = TwoPolygons();
  s.positions[2].y = NAN;
  Status st = ValidateScene(s, "x.glb");
  EXPECT_EQ(st.code(), StatusCode::kInvalidInput);
  EXPECT_TRUE(Contains(st, "x.glb: vertex 2 has a non-finite coordinate")) << st.message();
  EXPECT_EQ(s.polygon_count(), 2u);  // unchanged on error
}

TEST(ValidateSceneTest, RefusesIndexOutOfRange) {
  Scene s = TwoPolygons();
  s.polygons[1][1] = 99;
  Status st = ValidateScene(s, "x.glb");
  EXPECT_TRUE(Contains(st, "polygon 1 uses vertex 99 but there are only 5")) << st.message();
  Scene t = TwoPolygons();
  t.polygon_material[0] = 5;
  EXPECT_TRUE(Contains(ValidateScene(t, "x.glb"), "polygon 0 uses material 5"));
}

TEST(ValidateSceneTest, RefusesReflectanceOutsideUnitIntervalAndBadEmission) {
  for (float r : {1.0f, 1.5f, -0.1f, NAN}) {
    Scene s = TwoPolygons();
    s.materials[0].reflectance.y = r;
    Status st = ValidateScene(s, "x.glb");
    EXPECT_TRUE(Contains(st, "material 0 'grey': reflectance")) << r << ": " << st.message();
    EXPECT_TRUE(Contains(st, "outside [0, 1)"));
  }
  for (float e : {-1.f, INFINITY, NAN}) {
    Scene s = TwoPolygons();
    s.materials[0].emission.x = e;
    EXPECT_TRUE(Contains(ValidateScene(s, "x.glb"), "emission")) << e;
  }
}

TEST(ValidateSceneTest, DropsZeroAreaPolygonsWithACount) {
  Scene s = TwoPolygons();
  uint32_t e = s.AddVertex({2, 2, 2});
  s.AddTriangle(e, e, 0, 0);  // two equal corners
  s.AddTriangle(0, 1, s.AddVertex({3, 0, 0}), 0);  // collinear
  ValidationReport rep;
  ASSERT_TRUE(ValidateScene(s, "x.glb", &rep).ok());
  EXPECT_EQ(rep.dropped_zero_area, 2u);
  EXPECT_EQ(s.polygon_count(), 2u);
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_NE(rep.warnings[0].find("dropped 2 zero-area polygon(s)"), std::string::npos);
}

TEST(ValidateSceneTest, SplitsNonPlanarQuadIntoTriangles) {
  Scene s = TwoPolygons();
  s.positions[2].z = 0.2f;  // the quad is bent
  ValidationReport rep;
  ASSERT_TRUE(ValidateScene(s, "x.glb", &rep).ok());
  EXPECT_EQ(rep.split_nonplanar_quads, 1u);
  EXPECT_EQ(s.polygon_count(), 3u);
  for (size_t p = 0; p < s.polygon_count(); ++p) EXPECT_FALSE(s.IsQuad(p));
}

TEST(ValidateSceneTest, GeometryBytesCountsTheArrays) {
  Scene s = TwoPolygons();
  s.positions.shrink_to_fit();
  s.polygons.shrink_to_fit();
  s.polygon_material.shrink_to_fit();
  EXPECT_EQ(s.GeometryBytes(), 5 * sizeof(glm::vec3) + 2 * sizeof(PolygonIndices) + 2 * sizeof(uint32_t));
}

}  // namespace
}  // namespace hrad
