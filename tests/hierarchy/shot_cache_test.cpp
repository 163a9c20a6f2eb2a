// The radiosity textures' shot cache (RadiosityTextures::set_shot_cache_entries):
// a cached emitter value is never read after its node's value changed, by
// the end of an iteration (SwapUnshot), a write through unshot(), or ids
// freed by Prune() and given again by Split().
#include <array>
#include <utility>

#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "hierarchy/radiosity_texture.h"
#include "scene/procedural.h"

namespace hrad {
namespace {

class ShotCacheTest : public ::testing::Test {
 protected:
  ShotCacheTest() : scene_(MakeCornellBox()), hierarchy_(scene_), textures_(hierarchy_) {
    textures_.set_shot_cache_entries(64);
  }
  // What an emitter reads: the const accessor, which goes through the cache.
  glm::vec3 Read(TexelId t) const { return std::as_const(textures_).unshot(t); }

  Scene scene_;
  Hierarchy hierarchy_;
  RadiosityTextures textures_;
  const std::array<float, 4> areas_{0.25f, 0.25f, 0.25f, 0.25f};
};

TEST_F(ShotCacheTest, HitsWhileTheValueHoldsAndNeverAfter) {
  EXPECT_GT(textures_.shot_cache_bytes(), 64u * RadiosityTextures::kShotEntryBytes - 1);
  const TexelId root = RadiosityTextures::Root(0);
  const TexelId child{root.chunk, textures_.Split(root, areas_)};
  textures_.unshot(child) = glm::vec3(1.f);
  textures_.next_unshot(child) = glm::vec3(2.f);
  EXPECT_EQ(Read(child), glm::vec3(1.f));
  const uint64_t hits = textures_.shot_cache_hits();
  EXPECT_EQ(Read(child), glm::vec3(1.f));
  EXPECT_EQ(textures_.shot_cache_hits(), hits + 1);  // the second read is the cache's

  // A write through unshot() after a cached read.
  textures_.unshot(child) = glm::vec3(3.f);
  EXPECT_EQ(Read(child), glm::vec3(3.f));

  // The iteration's end: what was gathered is shot next.
  textures_.SwapUnshot();
  EXPECT_EQ(Read(child), glm::vec3(2.f));
  EXPECT_EQ(Read(child), glm::vec3(2.f));

  // Pruned and split again: the same ids, with the parent's value now.
  textures_.unshot(root) = glm::vec3(5.f);
  textures_.Prune(root);
  EXPECT_EQ(textures_.Split(root, areas_), child.node);
  EXPECT_EQ(Read(child), glm::vec3(5.f));
}

TEST_F(ShotCacheTest, OffByDefaultAndWhenSetToNone) {
  RadiosityTextures plain(hierarchy_);
  EXPECT_EQ(plain.shot_cache_bytes(), 0u);
  textures_.set_shot_cache_entries(0);
  EXPECT_EQ(textures_.shot_cache_bytes(), 0u);
  const TexelId root = RadiosityTextures::Root(0);
  const TexelId child{root.chunk, textures_.Split(root, areas_)};
  textures_.unshot(child) = glm::vec3(1.f);
  EXPECT_EQ(Read(child), glm::vec3(1.f));
  EXPECT_EQ(Read(child), glm::vec3(1.f));
  EXPECT_EQ(textures_.shot_cache_hits(), 0u);
}

}  // namespace
}  // namespace hrad
