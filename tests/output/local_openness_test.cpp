// FarView: the share of a point's far light that nothing within a reach
// blocks (output/local_openness.h).
#include "output/local_openness.h"

#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hrad/scene.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

// A 4 x 4 m floor (y = 0, facing up, polygon 0), a 1 x 1 m board facing
// down at height 0.05 over its corner x, z in [0, 1] (a shelf's lowest
// board, polygon 1), a ceiling at height 2 facing down (polygon 2, the only
// lit surface), a wall at x = -2 facing the room (polygon 3), and a thin
// cover 0.1 mm over the floor at x, z in [-1, -0.5] x [0.5, 1] (polygon 4).
Scene Room() {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  s.AddQuad(s.AddVertex({-2, 0, -2}), s.AddVertex({-2, 0, 2}), s.AddVertex({2, 0, 2}), s.AddVertex({2, 0, -2}), m);
  s.AddQuad(s.AddVertex({0, 0.05f, 0}), s.AddVertex({1, 0.05f, 0}), s.AddVertex({1, 0.05f, 1}),
            s.AddVertex({0, 0.05f, 1}), m);
  s.AddQuad(s.AddVertex({-2, 2, -2}), s.AddVertex({2, 2, -2}), s.AddVertex({2, 2, 2}), s.AddVertex({-2, 2, 2}), m);
  s.AddQuad(s.AddVertex({-2, 0, -2}), s.AddVertex({-2, 2, -2}), s.AddVertex({-2, 2, 2}), s.AddVertex({-2, 0, 2}), m);
  s.AddQuad(s.AddVertex({-1, 1e-4f, 0.5f}), s.AddVertex({-1, 1e-4f, 1}), s.AddVertex({-0.5f, 1e-4f, 1}),
            s.AddVertex({-0.5f, 1e-4f, 0.5f}), m);
  return s;
}

class FarViewTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto built = Visibility::Build(scene_);
    ASSERT_TRUE(built.ok());
    visibility_ = std::move(*built);
  }
  // The ceiling's front sends 1, every other front 0, every back -1.
  // Cast to `largest` (the reach asked, by default), touching 1 mm.
  float Open(glm::vec3 x, float reach, uint64_t* rays = nullptr, float largest = 0.f) const {
    const FarLight light = [this](const Hit& hit, glm::vec3, glm::vec3 direction) {
      const auto c = scene_.Corners(hit.polygon);
      const glm::vec3 n = geometry::Normal(std::span<const glm::vec3>(c.data(), 4));
      if (glm::dot(n, direction) >= 0.f) return -1.f;
      return hit.polygon == 2 ? 1.f : 0.f;
    };
    uint64_t cast = 0;
    FarView view;
    view.Cast(*visibility_, 0, x, glm::vec3(0.f, 1.f, 0.f), 1e-3f, largest > 0.f ? largest : reach, light, &cast);
    if (rays != nullptr) *rays = cast;
    return view.Openness(reach);
  }
  const Scene scene_ = Room();
  std::unique_ptr<Visibility> visibility_;
};

TEST_F(FarViewTest, ABoardOverThePointBlocksTheLightBeyondItWithinReach) {
  const glm::vec3 under(0.5f, 0.f, 0.5f), open(1.5f, 0.f, -1.f), edge(0.02f, 0.f, 0.5f);
  // Under the board's middle, a ray within 0.5 m meets it but where it
  // leaves more than 84 degrees from the normal (1% of the cosine weight).
  uint64_t rays = 0;
  EXPECT_LE(Open(under, 0.5f, &rays), 1.f / kOpennessRays);
  // Each blocked ray is followed through the board to what it hid.
  EXPECT_GE(rays, static_cast<uint64_t>(kOpennessRays) * 3);
  // A reach shorter than the gap sees nothing block it, cast to that reach
  // or further (the same rays answer every reach up to the largest).
  EXPECT_EQ(Open(under, 0.04f), 1.f);
  EXPECT_EQ(Open(under, 0.04f, nullptr, 0.5f), 1.f);
  EXPECT_LE(Open(under, 0.5f, nullptr, 3.f), 1.f / kOpennessRays);
  // Away from the board all of it arrives; a short segment a direction
  // tells it, and nothing more is cast.
  EXPECT_EQ(Open(open, 0.5f, &rays), 1.f);
  EXPECT_EQ(rays, static_cast<uint64_t>(kOpennessRays));
  // Near its edge, part of it: the rays that leave under the edge.
  const float at_edge = Open(edge, 0.5f);
  EXPECT_GT(at_edge, 0.1f);
  EXPECT_LT(at_edge, 0.9f);
  // The same point draws the same rays.
  EXPECT_EQ(Open(edge, 0.5f), at_edge);
  EXPECT_EQ(Open(under, 0.f), 1.f);  // no reach: nothing blocks it
}

TEST_F(FarViewTest, AWallWithNothingLitBehindItIsNoShadow) {
  // At the wall's foot half the hemisphere is closed within the reach, but
  // behind the wall nothing is lit: the share of the far light is whole
  // (counting closed directions alone would give about a half).
  EXPECT_EQ(Open(glm::vec3(-1.99f, 0.f, 0.f), 0.5f), 1.f);
}

TEST_F(FarViewTest, ABackThePointTouchesIsNoShadow) {
  // At the edge of a cover 0.1 mm over the floor, the rays over the cover
  // meet its back within a millimetre: passed through, where a point a
  // millimetre away sees them open.
  EXPECT_GE(Open(glm::vec3(-1.f, 0.f, 0.75f), 0.5f), 0.95f);
}

}  // namespace
}  // namespace hrad
