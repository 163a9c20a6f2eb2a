#include "solver/memory_plan.h"

#include <cstdint>

#include <gtest/gtest.h>

namespace hrad {
namespace {

constexpr uint64_t kMiB = 1048576;
constexpr uint64_t kGiB = 1024 * kMiB;
constexpr double kEpsilon = 2e-4;  // the default

TEST(MemoryPlanTest, NoLimitIsInCore) {
  const MemoryPlan plan = PlanMemory(20'000'000, kEpsilon, Algorithm::kHrc, 0);
  EXPECT_EQ(plan.kind, MemoryPlan::Kind::kInCore);
  EXPECT_EQ(plan.budget_bytes, 0u);
  EXPECT_GT(plan.in_core_bytes, 20'000'000u * 2048u);  // measured peaks run 2-3 KB a polygon
}

TEST(MemoryPlanTest, ASceneThatFitsStaysInCore) {
  // SH (66,912 polygons) peaked at 167-206 MB in core: it fits 24 GiB.
  const MemoryPlan plan = PlanMemory(66'912, kEpsilon, Algorithm::kShoot, 24 * kGiB);
  EXPECT_EQ(plan.kind, MemoryPlan::Kind::kInCore);
  EXPECT_EQ(plan.budget_bytes, 0u);
}

TEST(MemoryPlanTest, TheInCoreEstimateGrowsWithPolygonsAndAFinerEpsilon) {
  const uint64_t base = PlanMemory(100'000, kEpsilon, Algorithm::kShoot, 0).in_core_bytes;
  EXPECT_GT(PlanMemory(200'000, kEpsilon, Algorithm::kShoot, 0).in_core_bytes, base);
  EXPECT_GT(PlanMemory(100'000, kEpsilon / 10, Algorithm::kShoot, 0).in_core_bytes, base);
  // A coarser epsilon keeps the per-polygon structures: no less.
  EXPECT_EQ(PlanMemory(100'000, kEpsilon * 10, Algorithm::kShoot, 0).in_core_bytes, base);
  // The standard solver peaked lower than the shooting solver on every hall.
  EXPECT_LT(PlanMemory(100'000, kEpsilon, Algorithm::kHrc, 0).in_core_bytes, base);
}

// The standard solver's estimate stays above the peaks measured since it
// weighs partly blocked links (fab1f42, `/usr/bin/time -v hrad solve`): SH
// (66,912 polygons) 214 MB at the default epsilon and 1,771 MB at 1e-5,
// MH (174,786) 419 MB, CH (696,640) 1,705 MB. A solve planned in core on
// an estimate below its peak is killed.
TEST(MemoryPlanTest, TheStandardSolversEstimateCoversItsMeasuredPeaks) {
  EXPECT_GT(PlanMemory(66'912, kEpsilon, Algorithm::kHrc, 0).in_core_bytes, 214'000'000u);
  EXPECT_GT(PlanMemory(66'912, 1e-5, Algorithm::kHrc, 0).in_core_bytes, 1'771'000'000u);
  EXPECT_GT(PlanMemory(174'786, kEpsilon, Algorithm::kHrc, 0).in_core_bytes, 419'000'000u);
  EXPECT_GT(PlanMemory(696'640, kEpsilon, Algorithm::kHrc, 0).in_core_bytes, 1'705'000'000u);
}

TEST(MemoryPlanTest, TheSwitchFallsWhereTheInCoreEstimateMeetsTheLimitsShare) {
  const uint64_t polygons = 5'000'000;  // XL
  const uint64_t in_core = PlanMemory(polygons, kEpsilon, Algorithm::kShoot, 0).in_core_bytes;
  const auto at = [&](double limit) {
    return PlanMemory(polygons, kEpsilon, Algorithm::kShoot, static_cast<uint64_t>(limit));
  };
  EXPECT_EQ(at(static_cast<double>(in_core) / kMemoryLimitShare + 1e6).kind, MemoryPlan::Kind::kInCore);
  const MemoryPlan below = at(static_cast<double>(in_core) / kMemoryLimitShare - 1e6);
  ASSERT_EQ(below.kind, MemoryPlan::Kind::kOutOfCore);
  EXPECT_LT(below.budget_bytes, in_core);
}

TEST(MemoryPlanTest, TheBudgetLeavesRoomForWhatItDoesNotCover) {
  // XXL on this machine class: 20 M polygons, 24 GiB. The budget, its
  // overshoot and the visibility structure (91 bytes a polygon measured on
  // XL) fit the limit's share; the budget is whole MiB and grows with the
  // limit.
  const uint64_t polygons = 20'026'224;
  const MemoryPlan plan = PlanMemory(polygons, kEpsilon, Algorithm::kShoot, 24 * kGiB);
  ASSERT_EQ(plan.kind, MemoryPlan::Kind::kOutOfCore);
  EXPECT_EQ(plan.budget_bytes % kMiB, 0u);
  const double peak = 1.05 * static_cast<double>(plan.budget_bytes) + 91.0 * static_cast<double>(polygons);
  EXPECT_LE(peak, kMemoryLimitShare * static_cast<double>(24 * kGiB));
  EXPECT_GT(peak, 0.8 * kMemoryLimitShare * static_cast<double>(24 * kGiB));  // and uses most of it
  const MemoryPlan larger = PlanMemory(polygons, kEpsilon, Algorithm::kShoot, 32 * kGiB);
  ASSERT_EQ(larger.kind, MemoryPlan::Kind::kOutOfCore);
  EXPECT_GT(larger.budget_bytes, plan.budget_bytes);
}

TEST(MemoryPlanTest, BelowTheLeastLimitTheSceneIsTooLarge) {
  const uint64_t polygons = 20'026'224;
  const MemoryPlan at_least = PlanMemory(polygons, kEpsilon, Algorithm::kShoot, 4 * kGiB);
  const uint64_t least = at_least.least_limit_bytes;
  // At least what a solve holds before any link (64 bytes a polygon) and
  // the visibility structure.
  EXPECT_GT(least, polygons * (64u + 91u));
  EXPECT_LT(least, 2 * polygons * (64u + 91u));
  EXPECT_EQ(PlanMemory(polygons, kEpsilon, Algorithm::kShoot, least + kMiB).kind, MemoryPlan::Kind::kOutOfCore);
  const MemoryPlan short_of = PlanMemory(polygons, kEpsilon, Algorithm::kShoot, least - kMiB);
  EXPECT_EQ(short_of.kind, MemoryPlan::Kind::kTooLarge);
  EXPECT_EQ(short_of.budget_bytes, 0u);
  EXPECT_EQ(short_of.least_limit_bytes, least);
}

}  // namespace
}  // namespace hrad
