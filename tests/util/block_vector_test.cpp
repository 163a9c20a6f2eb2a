#include "util/block_vector.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "util/state_archive.h"

namespace hrad {
namespace {

struct Rec {  // 24 bytes, as a link
  uint32_t a, b;
  float c, d;
  uint32_t e, f;
};

// A vector of the same operations beside it: every element and the
// capacity agree (the capacity is what a budget counts).
TEST(BlockVectorTest, MatchesAVectorAcrossBlocksIncludingItsCapacity) {
  BlockVector<Rec> blocks;
  std::vector<Rec> plain;
  static_assert(BlockVector<Rec>::kPerBlock == 2048);
  for (uint32_t i = 0; i < 10000; ++i) {
    const Rec r{i, 3 * i, 0.5f * static_cast<float>(i), -1.f, i ^ 0x55u, 7};
    blocks.push_back(r);
    plain.push_back(r);
    ASSERT_EQ(blocks.capacity(), plain.capacity()) << i;
  }
  blocks.reserve(20000);
  plain.reserve(20000);
  EXPECT_EQ(blocks.capacity(), plain.capacity());
  blocks.resize(15000, Rec{9, 9, 9.f, 9.f, 9, 9});
  plain.resize(15000, Rec{9, 9, 9.f, 9.f, 9, 9});
  blocks.resize(30000);  // past the capacity: grows as the vector does
  plain.resize(30000);
  EXPECT_EQ(blocks.capacity(), plain.capacity());
  for (int k = 0; k < 100; ++k) blocks.pop_back(), plain.pop_back();
  ASSERT_EQ(blocks.size(), plain.size());
  for (size_t i = 0; i < plain.size(); ++i) {
    ASSERT_EQ(blocks[i].a, plain[i].a) << i;
    ASSERT_EQ(blocks[i].c, plain[i].c) << i;
    ASSERT_EQ(blocks[i].e, plain[i].e) << i;
  }
  EXPECT_EQ(blocks.back().a, plain.back().a);
}

TEST(BlockVectorTest, KeepsElementsInPlaceAsItGrows) {
  BlockVector<uint32_t> v;
  v.push_back(1);
  const uint32_t* first = &v[0];
  for (uint32_t i = 0; i < 100000; ++i) v.push_back(i);
  EXPECT_EQ(&v[0], first);  // a vector would have moved it
  EXPECT_EQ(v[0], 1u);
  EXPECT_EQ(v[100000], 99999u);
}

TEST(BlockVectorTest, CopyMoveShrinkAndAssign) {
  BlockVector<uint8_t> v;
  v.assign(200000, 7);
  v[199999] = 3;
  BlockVector<uint8_t> copy = v;
  EXPECT_EQ(copy.size(), 200000u);
  EXPECT_EQ(copy.capacity(), v.capacity());
  EXPECT_EQ(copy[199999], 3);
  copy[0] = 1;
  EXPECT_EQ(v[0], 7);  // a deep copy
  BlockVector<uint8_t> moved = std::move(copy);
  EXPECT_EQ(moved[0], 1);
  EXPECT_EQ(copy.size(), 0u);
  moved.resize(10);
  moved.shrink_to_fit();
  EXPECT_EQ(moved.capacity(), 10u);
  EXPECT_EQ(moved[9], 7);
  moved.push_back(5);
  EXPECT_EQ(moved[10], 5);
  moved = {};
  EXPECT_EQ(moved.capacity(), 0u);
}

// A checkpoint holds a BlockVector as the bytes of the std::vector with the
// same elements and capacity, and reads it back whole.
// Shrinking unmaps the blocks past the size in runs of adjacent ones: the
// blocks kept (the last of them partly used) must stay mapped and intact,
// also when the run that was unmapped began right after them.
TEST(BlockVectorTest, ShrinkingUnmapsOnlyTheBlocksPastTheSize) {
  constexpr size_t kPer = BlockVector<Rec>::kPerBlock;
  BlockVector<Rec> v;
  for (uint32_t i = 0; i < 100 * kPer; ++i) v.push_back(Rec{i, i, 0.f, 0.f, i, i});
  for (size_t keep : {size_t{75} * kPer / 2, size_t{10} * kPer, size_t{1}}) {
    v.resize(keep);
    v.shrink_to_fit();
    ASSERT_EQ(v.capacity(), keep);
    for (uint32_t i = 0; i < keep; ++i) ASSERT_EQ(v[i].e, i) << keep;
    // Grows again into fresh blocks; the old ones still hold their values.
    for (uint32_t i = static_cast<uint32_t>(keep); i < keep + 3 * kPer; ++i) v.push_back(Rec{i, i, 0.f, 0.f, i, i});
    for (uint32_t i = 0; i < keep + 3 * kPer; ++i) ASSERT_EQ(v[i].e, i) << keep;
    v.resize(keep);
  }
}

TEST(BlockVectorTest, ArchivesAsTheVectorItReplaces) {
  BlockVector<float> blocks;
  std::vector<float> plain;
  for (int i = 0; i < 50000; ++i) {
    blocks.push_back(0.25f * static_cast<float>(i));
    plain.push_back(0.25f * static_cast<float>(i));
  }
  MemoryBytes a, b;
  StateWriter wa(a), wb(b);
  wa.Vector(blocks);
  wb.Vector(plain);
  ASSERT_TRUE(wa.Flush().ok());
  ASSERT_TRUE(wb.Flush().ok());
  EXPECT_EQ(a.bytes(), b.bytes());

  StateReader r(a, uint64_t{1} << 30);
  BlockVector<float> back;
  r.Vector(back);
  ASSERT_TRUE(r.status().ok()) << r.status().message();
  ASSERT_EQ(back.size(), plain.size());
  EXPECT_EQ(back.capacity(), plain.capacity());
  for (size_t i = 0; i < plain.size(); ++i) ASSERT_EQ(back[i], plain[i]) << i;

  // Cut short: refused, and the vector read into is left as it was.
  MemoryBytes cut(std::vector<uint8_t>(b.bytes().begin(), b.bytes().begin() + b.bytes().size() / 2));
  StateReader short_reader(cut, uint64_t{1} << 30);
  short_reader.Vector(back);
  EXPECT_FALSE(short_reader.status().ok());
  EXPECT_EQ(back.size(), plain.size());
}

}  // namespace
}  // namespace hrad
