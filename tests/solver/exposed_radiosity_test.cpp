// What a cluster sends through a link: its mean radiosity scaled to the
// samples the link's rays saw, in the standard solver
// (solver/exposed_radiosity.h) and in the shooting solver, with its mean
// unshot radiosity, whatever the size of the table that keeps the
// clusters' values (solver/exposed_unshot.h).
#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "solver/exposed_radiosity.h"
#include "solver/exposed_unshot.h"
#include "util/parallel.h"

namespace hrad {
namespace {

// A 4 x 4 m square and sixteen unit squares apart from it: about half of
// the root cluster's samples fall on the first, and the clusters below it
// split the rest.
Scene SquareAndTiles() {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  auto quad = [&](float x, float z, float size) {
    s.AddQuad(s.AddVertex({x, 0, z}), s.AddVertex({x, 0, z + size}), s.AddVertex({x + size, 0, z + size}),
              s.AddVertex({x + size, 0, z}), m);
  };
  quad(0.f, 0.f, 4.f);
  for (int i = 0; i < 16; ++i) quad(10.f + 3.f * static_cast<float>(i % 4), 3.f * static_cast<float>(i / 4), 1.f);
  return s;
}

// Which of the root's eight samples lie on the first square (polygon 0).
struct LitSamples {
  uint8_t mask = 0;
  int count = 0;
  bool usable() const { return count > 0 && count < 8; }
  // The mean of the eight samples' values, `lit` on the square, `dark` off it.
  float AllMean(float lit, float dark) const {
    return (lit * static_cast<float>(count) + dark * static_cast<float>(8 - count)) / 8.f;
  }
};
LitSamples SamplesOnTheSquare(const Hierarchy& h) {
  LitSamples s;
  const uint32_t root = h.root().index();
  if (h.sample_count(root) != 8) return s;
  for (uint32_t k = 0; k < 8; ++k)
    if (h.SamplePlaceOf(root, k).polygon == 0) s.mask |= static_cast<uint8_t>(1u << k), ++s.count;
  return s;
}

TEST(ExposedRadiosityTest, TheRatioIsTheSeenSamplesMeanOverAllOfThem) {
  Scene scene = SquareAndTiles();
  Hierarchy h(scene);
  const uint32_t root = h.root().index();
  const LitSamples s = SamplesOnTheSquare(h);
  ASSERT_TRUE(s.usable());
  ThreadPool pool(1);
  ExposedRadiosity exposed;
  // The first square lit (B = 3 a channel), the others dark (1).
  std::vector<glm::vec3> b(h.element_count(), glm::vec3(1.f));
  b[0] = glm::vec3(3.f);
  exposed.Update(h, b, pool);
  const uint8_t on_lit = s.mask;
  const float all_mean = s.AllMean(3.f, 1.f);
  EXPECT_FLOAT_EQ(exposed.Ratio(root, on_lit), 3.f / all_mean);
  EXPECT_FLOAT_EQ(exposed.Ratio(root, static_cast<uint8_t>(~on_lit)), 1.f / all_mean);
  EXPECT_FLOAT_EQ(exposed.Ratio(root, 0), 1.f);  // nothing seen: the mean
  // A uniform radiosity sends its mean whatever was seen.
  exposed.Update(h, std::vector<glm::vec3>(h.element_count(), glm::vec3(2.f)), pool);
  for (uint32_t mask = 1; mask < 256; mask += 37) EXPECT_FLOAT_EQ(exposed.Ratio(root, static_cast<uint8_t>(mask)), 1.f);
}

TEST(ExposedUnshotTest, TheRatioIsTheSeenSamplesMeanOverAllOfThemWhateverTheTable) {
  Scene scene = SquareAndTiles();
  Hierarchy h(scene);
  const uint32_t root = h.root().index();
  ASSERT_GT(h.cluster_count(), 1u);
  const LitSamples s = SamplesOnTheSquare(h);
  ASSERT_TRUE(s.usable());
  const uint8_t on_lit = s.mask;
  const float all_mean = s.AllMean(3.f, 1.f);
  // The first square's unshot radiosity 3 a channel, the others' 1.
  float lit_value = 3.f;
  auto unshot = [&](uint32_t polygon) { return glm::vec3(polygon == 0 ? lit_value : 1.f); };
  // A slot a cluster, and one slot that every cluster shares.
  for (size_t slots : {size_t{0}, size_t{1}}) {
    ExposedUnshot exposed;
    exposed.Reset(h.cluster_count(), slots);
    exposed.NewShot();
    lit_value = 3.f;
    // The values are kept in 255ths of the square root of the largest:
    // within 1% of the exact ratios.
    EXPECT_NEAR(exposed.Ratio(h, root, on_lit, unshot), 3.f / all_mean, 0.01f * 3.f / all_mean);
    EXPECT_NEAR(exposed.Ratio(h, root, static_cast<uint8_t>(~on_lit), unshot), 1.f / all_mean, 0.01f / all_mean);
    EXPECT_EQ(exposed.Ratio(h, root, 0, unshot), 1.f);  // nothing seen: the mean
    // Another cluster takes the only slot, and the root's values are found again.
    for (uint32_t c = 1; c < h.cluster_count(); ++c)
      if (h.sample_count(c) > 0) exposed.Ratio(h, c, 1, unshot);
    EXPECT_NEAR(exposed.Ratio(h, root, on_lit, unshot), 3.f / all_mean, 0.01f * 3.f / all_mean);
    // Within a shot the values are kept; a new shot reads them again.
    const uint64_t finds = exposed.finds();
    lit_value = 1.f;
    exposed.Ratio(h, root, on_lit, unshot);
    if (slots == 0) {
      EXPECT_EQ(exposed.finds(), finds);
    }
    exposed.NewShot();
    // A uniform unshot radiosity sends its mean exactly, whatever was seen.
    for (uint32_t mask = 1; mask < 256; mask += 37)
      EXPECT_EQ(exposed.Ratio(h, root, static_cast<uint8_t>(mask), unshot), 1.f);
    EXPECT_GT(exposed.finds(), finds);
    // Nothing to shoot: the mean (no division by 0).
    lit_value = 0.f;
    auto dark = [](uint32_t) { return glm::vec3(0.f); };
    exposed.NewShot();
    EXPECT_EQ(exposed.Ratio(h, root, on_lit, dark), 1.f);
  }
}

TEST(ExposedUnshotTest, ABudgetGetsA64thOfItAtMostASlotACluster) {
  EXPECT_EQ(ExposedUnshot::SlotsFor(1000000, 64u << 20), (64u << 20) / 64 / ExposedUnshot::kSlotBytes);
  EXPECT_EQ(ExposedUnshot::SlotsFor(100, 64u << 20), 100u);
  EXPECT_EQ(ExposedUnshot::SlotsFor(100, 10), 1u);
}

}  // namespace
}  // namespace hrad
