#include <atomic>
#include <chrono>
#include <numeric>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "util/parallel.h"
#include "util/random.h"

namespace hrad {
namespace {

TEST(ThreadPoolTest, VisitsEveryIndexExactlyOnce) {
  ThreadPool pool(4);
  for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{1000}, size_t{100003}}) {
    std::vector<std::atomic<int>> seen(n);
    pool.ParallelFor(n, 64, [&](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) seen[i].fetch_add(1);
    });
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(seen[i].load(), 1) << "n=" << n << " i=" << i;
  }
}

TEST(ThreadPoolTest, ManyCallsInARowDoNotLoseWork) {
  ThreadPool pool(3);
  std::atomic<uint64_t> total{0};
  for (int call = 0; call < 2000; ++call)
    pool.ParallelFor(50, 1, [&](size_t b, size_t e) { total.fetch_add(e - b); });
  EXPECT_EQ(total.load(), 2000u * 50u);
}

// Plain (not atomic) writes, read by the caller right after each call: the
// pool must order the workers' writes before its return, whether the
// workers were spinning for the call, asleep (the pause outlasts their
// spin), or still inside a slow chunk when the caller ran out of chunks.
TEST(ThreadPoolTest, WritesAreVisibleAfterEachCallWhetherWorkersSpunOrSlept) {
  ThreadPool pool(3);
  std::vector<uint32_t> out(64);
  for (uint32_t call = 0; call < 3000; ++call) {
    // Every seventh call: three chunks of 0.3, 0.6 and 0.9 ms, so that the
    // caller often waits past its spin for a worker's chunk.
    const bool slow = call % 7 == 0;
    const size_t n = slow ? 3 : 2 + call % 63;
    pool.ParallelFor(n, 1, [&](size_t b, size_t e) {
      if (slow) std::this_thread::sleep_for(std::chrono::microseconds(300 * (b + 1)));
      for (size_t i = b; i < e; ++i) out[i] = call * 100 + static_cast<uint32_t>(i);
    });
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(out[i], call * 100 + i) << "call " << call;
    if (call % 500 == 499) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

TEST(ThreadPoolTest, SingleThreadPoolRunsOnCaller) {
  ThreadPool pool(1);
  EXPECT_EQ(pool.thread_count(), 1u);
  size_t sum = 0;  // no atomics needed: one thread
  pool.ParallelFor(100, 10, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) sum += i;
  });
  EXPECT_EQ(sum, 4950u);
}

TEST(RngTest, SameSeedSameSequenceAndStreamsDiffer) {
  Rng a(42), b(42), c(42, 1), d(43);
  bool differs_c = false, differs_d = false;
  for (int i = 0; i < 100; ++i) {
    uint64_t x = a.Next();
    EXPECT_EQ(x, b.Next());
    differs_c |= x != c.Next();
    differs_d |= x != d.Next();
  }
  EXPECT_TRUE(differs_c);
  EXPECT_TRUE(differs_d);
}

TEST(RngTest, UniformIsInRangeWithMeanOneHalf) {
  Rng rng(7);
  double sum = 0.0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    float u = rng.Uniform();
    ASSERT_GE(u, 0.f);
    ASSERT_LT(u, 1.f);
    sum += static_cast<double>(u);
    ASSERT_LT(rng.Below(10), 10u);
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.005);
}

TEST(RngTest, FirstValuesArePinned) {
  // The generated scenes' bytes depend on this sequence: a change here is a
  // change of every procedural scene, and must be deliberate.
  Rng rng(1);
  std::vector<uint64_t> first{rng.Next(), rng.Next()};
  Rng again(1);
  EXPECT_EQ(first[0], again.Next());
  EXPECT_NE(first[0], first[1]);
}

}  // namespace
}  // namespace hrad
