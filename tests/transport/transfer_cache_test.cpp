#include "transport/transfer_cache.h"

#include <gtest/gtest.h>

namespace hrad {
namespace {

TEST(TransferCacheTest, FindsWhatWasStoredForThatDirectionOnly) {
  TransferCache cache(1024);
  EXPECT_FALSE(cache.Find(1, 2).has_value());
  cache.Store(1, 2, {0.25f, 0.5f, true}, 10);
  const auto hit = cache.Find(1, 2);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->unoccluded, 0.25f);
  EXPECT_EQ(hit->visibility, 0.5f);
  EXPECT_TRUE(hit->must_refine);
  EXPECT_FALSE(cache.Find(2, 1).has_value());
  EXPECT_EQ(cache.hits(), 1u);
}

// One slot: every pair collides. The slot keeps the dearer transfer (by
// cost class, log2 of the cost), takes one as dear or dearer, and updates
// its own pair whatever the cost.
TEST(TransferCacheTest, ACollisionKeepsTheDearerTransfer) {
  TransferCache cache(1);
  cache.Store(1, 2, {0.1f, 1.f, false}, 2000);  // a touching pair's quadrature
  cache.Store(3, 4, {0.2f, 1.f, false}, 40);    // a cheap pair: refused
  EXPECT_TRUE(cache.Find(1, 2).has_value());
  EXPECT_FALSE(cache.Find(3, 4).has_value());
  cache.Store(1, 2, {0.3f, 0.5f, false}, 3);  // the same pair: updated
  ASSERT_TRUE(cache.Find(1, 2).has_value());
  EXPECT_EQ(cache.Find(1, 2)->unoccluded, 0.3f);
  cache.Store(5, 6, {0.4f, 1.f, false}, 3);  // now as cheap: replaces it
  EXPECT_FALSE(cache.Find(1, 2).has_value());
  ASSERT_TRUE(cache.Find(5, 6).has_value());
  EXPECT_EQ(cache.Find(5, 6)->unoccluded, 0.4f);
}

// Both flags come back as stored, each alone, with the magnitudes (they
// share the sign bits), also for a zero coefficient; and the cost class
// comes back as its lower bound.
TEST(TransferCacheTest, FlagsAndCostClassRoundTrip) {
  TransferCache cache(1024);
  cache.Store(1, 2, {0.25f, 0.5f, false, true, 0xA5, 0x0F}, 1000);  // class 10: [512, 1024)
  cache.Store(3, 4, {0.f, 0.75f, true, false}, 1);
  cache.Store(5, 6, {0.f, 1.f, false, true}, 0);
  const auto a = cache.Find(1, 2), b = cache.Find(3, 4), c = cache.Find(5, 6);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->unoccluded, 0.25f);
  EXPECT_EQ(a->visibility, 0.5f);
  EXPECT_FALSE(a->must_refine);
  EXPECT_TRUE(a->overlap_measured);
  EXPECT_EQ(a->cost, 512u);
  EXPECT_EQ(a->receiver_seen, 0xA5);  // the samples its rays saw at each end
  EXPECT_EQ(a->emitter_seen, 0x0F);
  EXPECT_EQ(b->unoccluded, 0.f);
  EXPECT_EQ(b->visibility, 0.75f);
  EXPECT_TRUE(b->must_refine);
  EXPECT_FALSE(b->overlap_measured);
  EXPECT_EQ(b->cost, 1u);
  EXPECT_EQ(b->receiver_seen, 0);
  EXPECT_EQ(b->emitter_seen, 0);
  EXPECT_EQ(c->unoccluded, 0.f);
  EXPECT_TRUE(c->overlap_measured);
  EXPECT_EQ(c->cost, 0u);
}

TEST(TransferCacheTest, NoSlotsStoresNothing) {
  TransferCache cache(0);
  cache.Store(1, 2, {0.25f, 0.5f, false}, 10);
  EXPECT_FALSE(cache.Find(1, 2).has_value());
  EXPECT_EQ(cache.bytes(), 0u);
}

}  // namespace
}  // namespace hrad
