// BatchPairs: the fresh links' pair table of one batch finds what was put
// since its last Reset() and nothing else, however the keys collide.
#include "solver/batch_pairs.h"

#include <cstdint>
#include <set>

#include <gtest/gtest.h>

#include "util/random.h"

namespace hrad {
namespace {

TEST(BatchPairsTest, FindsWhatTheBatchHoldsAndForgetsItAtReset) {
  BatchPairs t;
  t.Reset(3);
  t.Insert(7, 70);
  t.Insert(0, 1);  // 0 is a key like any other
  t.Insert(UINT64_MAX, 2);
  EXPECT_EQ(t.Find(7), 70u);
  EXPECT_EQ(t.Find(0), 1u);
  EXPECT_EQ(t.Find(UINT64_MAX), 2u);
  EXPECT_FALSE(t.Find(8).has_value());
  t.Reset(3);
  EXPECT_FALSE(t.Find(7).has_value());
  EXPECT_FALSE(t.Find(0).has_value());
}

// A small batch after a large one probes its own few slots: it finds its
// entries, none of the large batch's (left in the slots past its own), and
// fills its share to the full.
TEST(BatchPairsTest, ASmallBatchAfterALargeOneUsesItsOwnSlots) {
  BatchPairs t;
  t.Reset(5000);
  for (uint64_t k = 0; k < 5000; ++k) t.Insert(k * 7919, static_cast<uint32_t>(k));
  const size_t slots = t.slot_count();
  for (int round = 0; round < 4; ++round) {
    t.Reset(8);  // 16 slots of its own
    for (uint64_t k = 0; k < 8; ++k) t.Insert(k * 7919 + static_cast<uint64_t>(round), static_cast<uint32_t>(100 + k));
    for (uint64_t k = 0; k < 8; ++k) EXPECT_EQ(t.Find(k * 7919 + static_cast<uint64_t>(round)), 100u + k);
    for (uint64_t k = 8; k < 5000; k += 97) EXPECT_FALSE(t.Find(k * 7919).has_value()) << k;
  }
  EXPECT_EQ(t.slot_count(), slots);  // nothing given back (the budget counts it)
}

TEST(BatchPairsTest, AFullBatchOfRandomKeysAndItsGrowth) {
  BatchPairs t;
  t.Reset(4);
  const size_t small = t.bytes();
  Rng rng(5);
  for (int round = 0; round < 3; ++round) {
    const size_t n = 5000;
    t.Reset(n);
    EXPECT_GE(t.slot_count(), 2 * n);
    std::set<uint64_t> keys;
    while (keys.size() < n) keys.insert(rng.Next() >> (round * 20));  // later rounds: keys packed low, colliding more
    uint32_t link = 0;
    for (uint64_t k : keys) t.Insert(k, link++);
    link = 0;
    for (uint64_t k : keys) EXPECT_EQ(t.Find(k), link++);
    for (int i = 0; i < 1000; ++i) {
      const uint64_t k = rng.Next();
      if (!keys.contains(k)) {
        EXPECT_FALSE(t.Find(k).has_value());
      }
    }
  }
  EXPECT_GT(t.bytes(), small);
  const size_t grown = t.bytes();
  t.Reset(2);  // never smaller: the budget counts what was allocated
  EXPECT_EQ(t.bytes(), grown);
}

}  // namespace
}  // namespace hrad
