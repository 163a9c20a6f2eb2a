// The per-thread cache of the clusters' samples gives what Hierarchy::
// Samples makes, for the hierarchy asked, on every thread.
#include "hierarchy/cluster_sample_cache.h"

#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <thread>
#include <vector>

#include "hierarchy/hierarchy.h"

namespace hrad {
namespace {

// n x n unit quads on the floor, at height y, each with a triangle above it.
Scene Grid(int n, float y) {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const float x = static_cast<float>(i), z = static_cast<float>(j);
      s.AddQuad(s.AddVertex({x, y, z}), s.AddVertex({x, y, z + 1}), s.AddVertex({x + 1, y, z + 1}),
                s.AddVertex({x + 1, y, z}), m);
      s.AddTriangle(s.AddVertex({x, y + 1, z}), s.AddVertex({x + 1, y + 1, z}), s.AddVertex({x, y + 1, z + 1}), m);
    }
  return s;
}

// Whether the cache's samples of every cluster are what Samples() makes.
::testing::AssertionResult MatchesSamples(const Hierarchy& h, uint32_t cluster, uint32_t slots = 256) {
  std::array<ClusterSample, ClusterSampleCache::kMaxSamples> made;
  const uint32_t n = h.Samples(cluster, made);
  const std::span<const ClusterSample> got = ClusterSampleCache::Get(h, cluster, slots);
  if (got.size() != n) return ::testing::AssertionFailure() << "cluster " << cluster << ": " << got.size() << " samples, not " << n;
  for (uint32_t k = 0; k < n; ++k)
    if (got[k].point != made[k].point || got[k].normal != made[k].normal)
      return ::testing::AssertionFailure() << "cluster " << cluster << ", sample " << k;
  return ::testing::AssertionSuccess();
}

TEST(ClusterSampleCacheTest, GivesEachHierarchyItsOwnSamples) {
  // Two hierarchies with the same cluster ids and other geometry, asked in
  // turns: a slot holding the other's cluster is not taken for this one's.
  const Scene low = Grid(12, 0.f), high = Grid(12, 5.f);
  const Hierarchy a(low, {.samples_per_cluster = 8}), b(high, {.samples_per_cluster = 8});
  ASSERT_EQ(a.cluster_count(), b.cluster_count());
  ASSERT_GT(a.cluster_count(), 64u);
  EXPECT_NE(a.instance(), b.instance());
  // A table smaller than the clusters (slots reused), and one larger.
  for (uint32_t slots : {16u, 1024u})
    for (int round = 0; round < 2; ++round)  // the second round finds them cached
      for (uint32_t c = 0; c < a.cluster_count(); ++c) {
        ASSERT_TRUE(MatchesSamples(a, c, slots));
        ASSERT_TRUE(MatchesSamples(b, c, slots));
        ASSERT_TRUE(MatchesSamples(a, c, slots));
      }
  // Fewer samples than the cache holds, and more (drawn every time).
  const Hierarchy few(low, {.samples_per_cluster = 3}), many(low, {.samples_per_cluster = 20});
  EXPECT_EQ(ClusterSampleCache::Get(few, 0, 256).size(), 3u);
  EXPECT_TRUE(MatchesSamples(few, 0));
  EXPECT_EQ(ClusterSampleCache::Get(many, 0, 256).size(), ClusterSampleCache::kMaxSamples);
  EXPECT_TRUE(MatchesSamples(many, 0));
}

TEST(ClusterSampleCacheTest, AHierarchyMadeAgainIsNotServedTheOldOnesSamples) {
  // The same address, likely, for another scene: its instance is new.
  const Scene low = Grid(6, 0.f), high = Grid(6, 5.f);
  auto h = std::make_unique<Hierarchy>(low, HierarchyOptions{});
  ASSERT_TRUE(MatchesSamples(*h, 0));
  const uint64_t old = h->instance();
  h.reset();
  h = std::make_unique<Hierarchy>(high, HierarchyOptions{});
  EXPECT_NE(h->instance(), old);
  EXPECT_TRUE(MatchesSamples(*h, 0));
  EXPECT_GT(ClusterSampleCache::Get(*h, 0, 256)[0].point.y, 4.f);
}

TEST(ClusterSampleCacheTest, EveryThreadReadsItsOwnTable) {
  const Scene scene = Grid(16, 0.f);
  const Hierarchy h(scene, {.samples_per_cluster = 8});
  std::vector<int> failures(4, 0);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < failures.size(); ++t)
    threads.emplace_back([&, t] {
      for (int pass = 0; pass < 3; ++pass)
        for (uint32_t c = static_cast<uint32_t>(t); c < h.cluster_count(); c += 2)
          if (!MatchesSamples(h, c)) ++failures[t];
    });
  for (std::thread& t : threads) t.join();
  for (int f : failures) EXPECT_EQ(f, 0);
  EXPECT_GE(ClusterSampleCache::SlotBytes(), ClusterSampleCache::kMaxSamples * sizeof(ClusterSample));
  // A solve's slots follow its clusters and its budget, up to the cap.
  const size_t ample = size_t{1} << 30, slot = ClusterSampleCache::SlotBytes();
  EXPECT_EQ(ClusterSampleCache::TotalSlots(1, ample), 1u);
  EXPECT_EQ(ClusterSampleCache::TotalSlots(20, ample), 32u);
  EXPECT_EQ(ClusterSampleCache::TotalSlots(1'000'000, ample), ClusterSampleCache::kMaxTotalSlots);
  EXPECT_EQ(ClusterSampleCache::TotalSlots(1'000'000, 100 * 64 * slot), 64u);
  EXPECT_EQ(ClusterSampleCache::TotalSlots(1'000'000, 64 * slot - 1), 0u);
}

}  // namespace
}  // namespace hrad
