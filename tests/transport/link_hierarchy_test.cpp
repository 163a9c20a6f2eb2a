#include "transport/link_hierarchy.h"

#include <gtest/gtest.h>

namespace hrad {
namespace {

// The sibling word holds a 30-bit id and two flags: setting any one of the
// three leaves the other two as they were.
TEST(HierLinkTest, SiblingAndFlagsAreIndependent) {
  HierLink l;
  EXPECT_EQ(l.next_sibling(), kNoLink);
  EXPECT_FALSE(l.must_refine());
  EXPECT_FALSE(l.overlap_measured());
  l.set_must_refine(true);
  l.set_next_sibling(kNoLink - 1);  // the largest id
  EXPECT_TRUE(l.must_refine());
  EXPECT_FALSE(l.overlap_measured());
  EXPECT_EQ(l.next_sibling(), kNoLink - 1);
  l.set_overlap_measured(true);
  l.set_must_refine(false);
  EXPECT_FALSE(l.must_refine());
  EXPECT_TRUE(l.overlap_measured());
  EXPECT_EQ(l.next_sibling(), kNoLink - 1);
  l.set_next_sibling(7);
  EXPECT_EQ(l.next_sibling(), 7u);
  EXPECT_TRUE(l.overlap_measured());
  l.set_overlap_measured(false);
  EXPECT_FALSE(l.overlap_measured());
  EXPECT_EQ(l.next_sibling(), 7u);
}

TEST(LinkPoolTest, FreedSlotsAreReused) {
  LinkPool pool;
  HierLink l;
  const uint32_t a = pool.Allocate(l), b = pool.Allocate(l);
  EXPECT_NE(a, b);
  EXPECT_EQ(pool.live(), 2u);
  pool.Free(a);
  EXPECT_TRUE(pool.is_free(a));
  EXPECT_EQ(pool.live(), 1u);
  EXPECT_EQ(pool.Allocate(l), a);
  EXPECT_FALSE(pool.is_free(a));
  EXPECT_EQ(pool.slot_count(), 2u);
}

}  // namespace
}  // namespace hrad
