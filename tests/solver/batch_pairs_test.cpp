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
