// What a cluster sends through a link (solver/exposed_radiosity.h): its
// mean radiosity scaled to the samples the link's rays saw.
#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "solver/exposed_radiosity.h"
#include "util/parallel.h"

namespace hrad {
namespace {

Scene TwoSquares() {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    s.AddQuad(s.AddVertex(a), s.AddVertex(b), s.AddVertex(c), s.AddVertex(d), m);
  };
  quad({0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0});
  quad({3, 0, 0}, {3, 0, 1}, {4, 0, 1}, {4, 0, 0});
  return s;
}

TEST(ExposedRadiosityTest, TheRatioIsTheSeenSamplesMeanOverAllOfThem) {
  Scene scene = TwoSquares();
  Hierarchy h(scene);
  const uint32_t root = h.root().index();
  ASSERT_EQ(h.sample_count(root), 8u);
  ThreadPool pool(1);
  ExposedRadiosity exposed;
  // The first square lit (B = 3 a channel), the second dark (1).
  std::vector<glm::vec3> b(h.element_count(), glm::vec3(1.f));
  b[0] = glm::vec3(3.f);
  exposed.Update(h, b, pool);
  uint8_t on_lit = 0;
  int lit = 0;
  for (uint32_t k = 0; k < 8; ++k)
    if (h.SamplePlaceOf(root, k).polygon == 0) on_lit |= static_cast<uint8_t>(1u << k), ++lit;
  ASSERT_GT(lit, 0);
  ASSERT_LT(lit, 8);
  const float all_mean = (3.f * static_cast<float>(lit) + static_cast<float>(8 - lit)) / 8.f;
  EXPECT_FLOAT_EQ(exposed.Ratio(root, on_lit), 3.f / all_mean);
  EXPECT_FLOAT_EQ(exposed.Ratio(root, static_cast<uint8_t>(~on_lit)), 1.f / all_mean);
  EXPECT_FLOAT_EQ(exposed.Ratio(root, 0), 1.f);  // nothing seen: the mean
  // A uniform radiosity sends its mean whatever was seen.
  exposed.Update(h, std::vector<glm::vec3>(h.element_count(), glm::vec3(2.f)), pool);
  for (uint32_t mask = 1; mask < 256; mask += 37) EXPECT_FLOAT_EQ(exposed.Ratio(root, static_cast<uint8_t>(mask)), 1.f);
}

}  // namespace
}  // namespace hrad
