// Interpolating a lit scene's vertex radiosity (render/lit_shader.h).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "render/lit_shader.h"

namespace hrad {
namespace {

constexpr float kTol = 1e-5f;

// The unit square as one quad (0,0) (1,0) (1,1) (0,1) in the z = 0 plane,
// vertex radiosity 0, 1, 2, 3 (red), and as a triangle (0, 1, 2).
Scene Square(bool quad) {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  const uint32_t a = s.AddVertex({0, 0, 0}), b = s.AddVertex({1, 0, 0}), c = s.AddVertex({1, 1, 0}),
                 d = s.AddVertex({0, 1, 0});
  if (quad) {
    s.AddQuad(a, b, c, d, m);
  } else {
    s.AddTriangle(a, b, c, m);
  }
  return s;
}

const std::vector<glm::vec3> kRadiosity = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};

TEST(LitShaderTest, TriangleIsBarycentric) {
  const Scene s = Square(false);
  EXPECT_NEAR(InterpolateVertexRadiosity(s, kRadiosity, 0, {1, 0, 0}).x, 1.f, kTol);       // a corner
  EXPECT_NEAR(InterpolateVertexRadiosity(s, kRadiosity, 0, {2.f / 3, 1.f / 3, 0}).x, 1.f, kTol);  // centroid: (0+1+2)/3
  EXPECT_NEAR(InterpolateVertexRadiosity(s, kRadiosity, 0, {0.5f, 0, 0}).x, 0.5f, kTol);   // mid-edge
  // Just off the triangle: the nearest edge's value, never beyond the corners'.
  const float off = InterpolateVertexRadiosity(s, kRadiosity, 0, {1.001f, 0.5f, 0}).x;
  EXPECT_NEAR(off, 1.5f, 1e-2f);
}

TEST(LitShaderTest, QuadIsItsTwoTriangles) {
  const Scene s = Square(true);
  // In (0, 1, 2): as the triangle above.
  EXPECT_NEAR(InterpolateVertexRadiosity(s, kRadiosity, 0, {0.75f, 0.25f, 0}).x, 0.25f * 0 + 0.5f * 1 + 0.25f * 2, kTol);
  // In (0, 2, 3): the fourth vertex counts.
  EXPECT_NEAR(InterpolateVertexRadiosity(s, kRadiosity, 0, {0, 1, 0}).x, 3.f, kTol);
  EXPECT_NEAR(InterpolateVertexRadiosity(s, kRadiosity, 0, {0.25f, 0.75f, 0}).x, 0.25f * 0 + 0.25f * 2 + 0.5f * 3,
              kTol);
  // The diagonal is shared: both triangles agree on it.
  EXPECT_NEAR(InterpolateVertexRadiosity(s, kRadiosity, 0, {0.5f, 0.5f, 0}).x, 1.f, kTol);
}

TEST(LitShaderTest, ShaderGivesRadianceAtTheHit) {
  const Scene s = Square(true);
  const Shader shader = LitShader(s, kRadiosity, {0.5f, 0.5f, 2.f});
  Hit hit;
  hit.polygon = 0;
  hit.t = 2.f;  // from (0.5, 0.5, 2) along -z: the centre
  EXPECT_NEAR(shader(hit, {0, 0, -1}).x, 1.f / static_cast<float>(M_PI), kTol);
}

}  // namespace
}  // namespace hrad
