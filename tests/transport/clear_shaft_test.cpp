// ShaftIsClear: a proof, never a guess. Where it says clear, no segment
// between the two elements is blocked; blockers inside the hull, and an
// element across the other's plane, are never proven clear.
#include <array>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "transport/clear_shaft.h"
#include "util/random.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

constexpr float kTolerance = 1e-6f;

struct Builder {
  Scene scene;
  uint32_t grey = scene.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  // A quad with corners in order (its normal by the right hand).
  uint32_t Quad(glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    scene.AddQuad(scene.AddVertex(a), scene.AddVertex(b), scene.AddVertex(c), scene.AddVertex(d), grey);
    return static_cast<uint32_t>(scene.polygon_count() - 1);
  }
  // A square of side s centred at (x, y, z), horizontal, facing up or down.
  uint32_t Horizontal(float x, float y, float z, float s, bool up) {
    const float h = 0.5f * s;
    if (up) return Quad({x - h, y, z - h}, {x - h, y, z + h}, {x + h, y, z + h}, {x + h, y, z - h});
    return Quad({x - h, y, z - h}, {x + h, y, z - h}, {x + h, y, z + h}, {x - h, y, z + h});
  }
};

// A floor (0) and a ceiling (1) a metre above it, 1 x 1 m, facing each
// other, and whatever else the case adds.
Builder FloorAndCeiling() {
  Builder b;
  b.Horizontal(0.f, 0.f, 0.f, 1.f, true);
  b.Horizontal(0.f, 1.f, 0.f, 1.f, false);
  return b;
}

bool Clear(const Scene& scene, uint32_t a, uint32_t b) {
  Hierarchy h(scene);
  return ShaftIsClear(h, a, b, kTolerance);
}

TEST(ClearShaftTest, EmptyShaftIsClear) {
  Builder b = FloorAndCeiling();
  EXPECT_TRUE(Clear(b.scene, 0, 1));
  EXPECT_TRUE(Clear(b.scene, 1, 0));
}

TEST(ClearShaftTest, ABlockerInsideIsFound) {
  Builder b = FloorAndCeiling();
  b.Horizontal(0.2f, 0.5f, -0.1f, 0.1f, true);  // a small tile half way up
  EXPECT_FALSE(Clear(b.scene, 0, 1));
}

TEST(ClearShaftTest, APolygonBesideTheShaftIsNotInIt) {
  Builder b = FloorAndCeiling();
  b.Horizontal(2.f, 0.5f, 0.f, 0.5f, true);                                      // out to the side
  b.Quad({0.6f, 0.2f, -0.5f}, {0.6f, 0.8f, -0.5f}, {0.6f, 0.8f, 0.5f}, {0.6f, 0.2f, 0.5f});  // a wall beside it
  EXPECT_TRUE(Clear(b.scene, 0, 1));
}

TEST(ClearShaftTest, WallsTouchingTheShaftDoNotBlockIt) {
  // The floor and ceiling of a closed box: its four walls meet both along
  // their edges, and its neighbouring floor tile lies in the floor's plane.
  Builder b = FloorAndCeiling();
  b.Quad({-0.5f, 0.f, -0.5f}, {-0.5f, 1.f, -0.5f}, {-0.5f, 1.f, 0.5f}, {-0.5f, 0.f, 0.5f});
  b.Quad({0.5f, 0.f, 0.5f}, {0.5f, 1.f, 0.5f}, {0.5f, 1.f, -0.5f}, {0.5f, 0.f, -0.5f});
  b.Quad({-0.5f, 0.f, 0.5f}, {-0.5f, 1.f, 0.5f}, {0.5f, 1.f, 0.5f}, {0.5f, 0.f, 0.5f});
  b.Quad({0.5f, 0.f, -0.5f}, {0.5f, 1.f, -0.5f}, {-0.5f, 1.f, -0.5f}, {-0.5f, 0.f, -0.5f});
  b.Horizontal(1.f, 0.f, 0.f, 1.f, true);
  EXPECT_TRUE(Clear(b.scene, 0, 1));
  // A wall leaning into the box from its top edge enters the hull.
  b.Quad({-0.5f, 1.f, -0.5f}, {-0.3f, 0.4f, -0.5f}, {-0.3f, 0.4f, 0.5f}, {-0.5f, 1.f, 0.5f});
  EXPECT_FALSE(Clear(b.scene, 0, 1));
}

TEST(ClearShaftTest, APolygonOnAFacePlaneOutsideDoesNotBlockIt) {
  // A recessed lamp's housing: walls rising from the ceiling's edges away
  // from the floor touch the hull along those edges only.
  Builder b = FloorAndCeiling();
  b.Quad({0.5f, 1.f, -0.5f}, {0.5f, 1.1f, -0.5f}, {0.5f, 1.1f, 0.5f}, {0.5f, 1.f, 0.5f});
  b.Quad({-0.5f, 1.f, 0.5f}, {-0.5f, 1.1f, 0.5f}, {-0.5f, 1.1f, -0.5f}, {-0.5f, 1.f, -0.5f});
  EXPECT_TRUE(Clear(b.scene, 0, 1));
  // The same walls hanging down into the room enter it.
  b.Quad({0.5f, 0.9f, -0.5f}, {0.5f, 1.f, -0.5f}, {0.5f, 1.f, 0.5f}, {0.4f, 0.9f, 0.5f});
  EXPECT_FALSE(Clear(b.scene, 0, 1));
}

TEST(ClearShaftTest, AnElementAcrossTheOthersPlaneIsProvenOnlyWhenAsked) {
  // A floor and a wall standing on its middle: the floor's points behind
  // the wall cannot see it, and a link's rays from them would meet the wall
  // itself; a point's exact form factor is 0 there whatever the rays say.
  Builder b;
  b.Horizontal(0.f, 0.f, 0.f, 1.f, true);
  b.Quad({0.f, 0.f, 0.5f}, {0.f, 1.f, 0.5f}, {0.f, 1.f, -0.5f}, {0.f, 0.f, -0.5f});  // facing +x
  EXPECT_FALSE(Clear(b.scene, 0, 1));
  Hierarchy h(b.scene);
  EXPECT_TRUE(ShaftIsClear(h, 0, 1, kTolerance, Across::kProve));
  b.Horizontal(0.2f, 0.3f, 0.f, 0.1f, true);  // a tile in front of the wall
  Hierarchy cluttered(b.scene);
  EXPECT_FALSE(ShaftIsClear(cluttered, 0, 1, kTolerance, Across::kProve));
}

// Random clutter between random pairs: wherever the proof says clear, 256
// segments between random points of the two polygons are all unblocked.
TEST(ClearShaftTest, AProvenShaftBlocksNoSegment) {
  Builder b;
  Rng rng(7);
  auto uniform = [&](float lo, float hi) { return lo + (hi - lo) * static_cast<float>(rng.UniformDouble()); };
  for (int i = 0; i < 60; ++i) {
    const glm::vec3 c(uniform(0.f, 4.f), uniform(0.f, 4.f), uniform(0.f, 4.f));
    const glm::vec3 u = glm::normalize(glm::vec3(uniform(-1.f, 1.f), uniform(-1.f, 1.f), uniform(-1.f, 1.f)));
    glm::vec3 v = glm::cross(u, glm::normalize(glm::vec3(uniform(-1.f, 1.f), uniform(-1.f, 1.f), uniform(-1.f, 1.f))));
    v = glm::normalize(v);
    const float s = uniform(0.05f, 0.3f);
    b.Quad(c - s * u - s * v, c + s * u - s * v, c + s * u + s * v, c - s * u + s * v);
  }
  const Scene& scene = b.scene;
  Hierarchy h(scene);
  auto vis = Visibility::Build(scene);
  ASSERT_TRUE(vis.ok());
  int clear = 0, blocked = 0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p)
    for (uint32_t q = p + 1; q < scene.polygon_count(); ++q) {
      if (!ShaftIsClear(h, p, q, kTolerance)) {
        ++blocked;
        continue;
      }
      ++clear;
      const std::array<glm::vec3, 4> cp = scene.Corners(p), cq = scene.Corners(q);
      std::vector<Segment> segments(256);
      for (Segment& seg : segments) {
        auto point = [&](const std::array<glm::vec3, 4>& c) {
          const float x = uniform(0.02f, 0.98f), y = uniform(0.02f, 0.98f);
          return (1.f - x) * (1.f - y) * c[0] + x * (1.f - y) * c[1] + x * y * c[2] + (1.f - x) * y * c[3];
        };
        seg = {point(cp), point(cq)};
      }
      std::vector<uint8_t> visible(segments.size());
      (*vis)->TestSegmentsSerial(segments, visible);
      for (size_t k = 0; k < visible.size(); ++k) ASSERT_EQ(visible[k], 1) << "polygons " << p << ", " << q;
    }
  // Both answers occur (the clutter is neither empty nor solid).
  EXPECT_GT(clear, 200);
  EXPECT_GT(blocked, 200);
}

}  // namespace
}  // namespace hrad
