// LocalOpenness: the share of a point's cosine hemisphere that nothing
// closes within a reach (output/local_openness.h).
#include "output/local_openness.h"

#include <gtest/gtest.h>

#include "hrad/scene.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

// A 4 x 4 m floor (y = 0, facing up) and a 1 x 1 m board facing down at
// height 0.05 over its corner x, z in [0, 1]: a shelf's lowest board.
Scene FloorAndBoard() {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  s.AddQuad(s.AddVertex({-2, 0, -2}), s.AddVertex({-2, 0, 2}), s.AddVertex({2, 0, 2}), s.AddVertex({2, 0, -2}), m);
  s.AddQuad(s.AddVertex({0, 0.05f, 0}), s.AddVertex({1, 0.05f, 0}), s.AddVertex({1, 0.05f, 1}),
            s.AddVertex({0, 0.05f, 1}), m);
  return s;
}

TEST(LocalOpennessTest, ABoardOverThePointClosesItsHemisphereWithinReach) {
  const Scene scene = FloorAndBoard();
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  const glm::vec3 up(0.f, 1.f, 0.f);
  const glm::vec3 under(0.5f, 0.f, 0.5f), open(-1.f, 0.f, -1.f), edge(0.02f, 0.f, 0.5f);
  // Under the board's middle, a ray within 0.5 m meets it but where it
  // leaves more than 84 degrees from the normal (1% of the cosine weight).
  EXPECT_LE(LocalOpenness(**visibility, under, up, 0.5f), 1.f / kOpennessRays);
  // A reach shorter than the gap sees nothing close it.
  EXPECT_EQ(LocalOpenness(**visibility, under, up, 0.04f), 1.f);
  // Away from the board the hemisphere is open.
  EXPECT_EQ(LocalOpenness(**visibility, open, up, 0.5f), 1.f);
  // Near its edge, part of it: the rays that leave under the edge.
  const float at_edge = LocalOpenness(**visibility, edge, up, 0.5f);
  EXPECT_GT(at_edge, 0.1f);
  EXPECT_LT(at_edge, 0.9f);
  // The same point draws the same rays.
  EXPECT_EQ(LocalOpenness(**visibility, edge, up, 0.5f), at_edge);
  EXPECT_EQ(LocalOpenness(**visibility, under, up, 0.f), 1.f);  // no reach: nothing closes it
}

}  // namespace
}  // namespace hrad
