// The radiosity textures' roots: what a root shoots (U) stays in memory for
// every polygon, what it gathers for the next shot (U') lives in its chunk
// and leaves memory with it, and SwapUnshot() brings it out of a stored
// chunk without making the chunk resident again.
#include <array>
#include <map>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "hierarchy/radiosity_texture.h"
#include "scene/procedural.h"

namespace hrad {
namespace {

// Chunks kept as bytes in a map; Balance() evicts nothing by itself.
class MapBacking : public TextureBacking {
 public:
  void Read(uint32_t chunk, std::vector<uint8_t>& bytes) override {
    ++reads;
    bytes = pages.at(chunk);
  }
  void Balance(uint32_t) override {}
  std::map<uint32_t, std::vector<uint8_t>> pages;
  int reads = 0;
};

class RootUnshotTest : public ::testing::Test {
 protected:
  RootUnshotTest() : scene_(MakeCornellBox()), hierarchy_(scene_), textures_(hierarchy_) {
    textures_.set_backing(&backing_);
  }
  void Evict(uint32_t chunk) {
    textures_.EncodeChunk(chunk, backing_.pages[chunk]);
    textures_.Evict(chunk);
  }
  glm::vec3 Shot(TexelId t) const { return std::as_const(textures_).unshot(t); }

  Scene scene_;
  Hierarchy hierarchy_;
  RadiosityTextures textures_;
  MapBacking backing_;
  const std::array<float, 4> areas_{0.25f, 0.25f, 0.25f, 0.25f};
};

TEST_F(RootUnshotTest, OnlyWhatIsShotStaysInMemory) {
  // 12 bytes a polygon outside the chunks (was 24: U and U' both).
  EXPECT_EQ(textures_.root_shot_bytes(), scene_.polygon_count() * sizeof(glm::vec3));
  EXPECT_EQ(RadiosityTextures::kBytesPerNode - RadiosityTextures::kChunkBytesPerRoot, sizeof(glm::vec3));
}

TEST_F(RootUnshotTest, GatheredValuesComeBackFromAStoredChunkAtTheSwap) {
  const TexelId a = RadiosityTextures::Root(0), b = RadiosityTextures::Root(1);
  textures_.Reflect(a, glm::vec3(1.f, 2.f, 3.f));
  textures_.next_unshot(b) = glm::vec3(4.f);
  const glm::vec3 shot_a = Shot(a);  // the emission as built, unchanged by what was gathered
  EXPECT_EQ(shot_a, scene_.MaterialOf(0).emission);
  Evict(0);
  ASSERT_FALSE(textures_.IsResident(0));
  EXPECT_EQ(Shot(a), shot_a);  // read without the chunk
  EXPECT_FALSE(textures_.IsResident(0));

  textures_.SwapUnshot();
  EXPECT_EQ(backing_.reads, 1);
  EXPECT_FALSE(textures_.IsResident(0));  // read into a copy, not brought back
  EXPECT_EQ(Shot(a), glm::vec3(1.f, 2.f, 3.f));
  EXPECT_EQ(Shot(b), glm::vec3(4.f));
  // A polygon that gathered nothing shoots nothing next.
  EXPECT_EQ(Shot(RadiosityTextures::Root(2)), glm::vec3(0.f));
}

TEST_F(RootUnshotTest, ChildrenOfARootTakeItsValuesAtEitherParity) {
  for (int swaps = 0; swaps < 2; ++swaps) {
    const TexelId root = RadiosityTextures::Root(static_cast<uint32_t>(3 + swaps));
    textures_.unshot(root) = glm::vec3(5.f);
    textures_.next_unshot(root) = glm::vec3(7.f);
    const TexelId child{root.chunk, textures_.Split(root, areas_)};
    EXPECT_EQ(Shot(child), glm::vec3(5.f)) << swaps << " swaps";
    EXPECT_EQ(textures_.next_unshot(child), glm::vec3(7.f)) << swaps << " swaps";
    textures_.SwapUnshot();
    EXPECT_EQ(Shot(child), glm::vec3(7.f)) << swaps << " swaps";
    EXPECT_EQ(Shot(root), glm::vec3(7.f)) << swaps << " swaps";
  }
}

}  // namespace
}  // namespace hrad
