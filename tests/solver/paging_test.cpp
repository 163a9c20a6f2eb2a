// Link branches out of core (solver/transfer_pages.h): a solve that pages
// its evaluated transfers and reads them back gives the in-core radiosity
// bit for bit with fewer rays; a store that fails turns paging off and the
// result stays the same; a page of another link is never read as this
// link's.
#include <cstring>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "scene/procedural.h"
#include "solver/shooting_solver.h"
#include "solution_bits.h"
#include "solver/transfer_pages.h"
#include "storage/fault_injecting_page_store.h"
#include "storage/memory_page_store.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

class PagingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = MakeCornellBox();
    ASSERT_TRUE(ValidateScene(scene_, "cornell").ok());
    options_.algorithm = Algorithm::kShoot;
    options_.memory_budget_bytes = 250'000;  // links below a cut-off, evaluated again each shot
    auto v = Visibility::Build(scene_);
    ASSERT_TRUE(v.ok());
    visibility_ = std::move(*v);
    ShootingSolver in_core(scene_, *visibility_, options_);
    ASSERT_TRUE(in_core.Run(in_core_stats_, {}).ok());
    ASSERT_GE(in_core_stats_.cutoff_depth, 0) << "the budget must bind for links to leave memory";
    expected_ = RadiosityBits(in_core);
  }

  // Solves with pages over `store`; returns the solver's stats.
  SolveStats SolvePaged(storage::PageStore& store, TransferPages** pages_out = nullptr) {
    paged_ = std::make_unique<storage::PagedStore>(store);
    pages_ = std::make_unique<TransferPages>(*paged_, 2 << 20);
    if (pages_out) *pages_out = pages_.get();
    ShootingSolver solver(scene_, *visibility_, options_);
    solver.set_pages(pages_.get());
    SolveStats s;
    EXPECT_TRUE(solver.Run(s, {}).ok());
    bits_ = RadiosityBits(solver);
    return s;
  }

  Scene scene_;
  SolverOptions options_;
  std::unique_ptr<Visibility> visibility_;
  SolveStats in_core_stats_;
  std::vector<float> expected_, bits_;
  std::unique_ptr<storage::PagedStore> paged_;
  std::unique_ptr<TransferPages> pages_;
};

TEST_F(PagingTest, PagedSolveIsTheInCoreOneWithFewerRays) {
  auto store = storage::NewMemoryPageStore();
  TransferPages* pages = nullptr;
  SolveStats s = SolvePaged(*store, &pages);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_EQ(s.iterations, in_core_stats_.iterations);
  EXPECT_EQ(s.links, in_core_stats_.links);
  EXPECT_GT(pages->stats().pages_written, 0u);
  EXPECT_GT(pages->stats().transfers_read, 0u);
  EXPECT_LT(s.rays, in_core_stats_.rays);
  EXPECT_TRUE(pages->failure().empty());
  std::printf("in core %llu rays, paged %llu rays (%llu transfers read back, %llu pages written)\n",
              static_cast<unsigned long long>(in_core_stats_.rays), static_cast<unsigned long long>(s.rays),
              static_cast<unsigned long long>(pages->stats().transfers_read),
              static_cast<unsigned long long>(pages->stats().pages_written));
  // A second solve over the same store reads back what the first paged.
  SolveStats again = SolvePaged(*store, &pages);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_LT(again.rays, s.rays);
}

TEST_F(PagingTest, FailingStoreTurnsPagingOffWithTheSameResult) {
  auto base = storage::NewMemoryPageStore();
  storage::FaultPlan plan;
  plan.disk_full_after_bytes = 20'000;
  storage::FaultInjectingPageStore full(*base, plan);
  TransferPages* pages = nullptr;
  SolvePaged(full, &pages);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_FALSE(pages->enabled());
  EXPECT_GT(pages->stats().failures, 0u);
  EXPECT_NE(pages->failure().find("space"), std::string::npos) << pages->failure();

  // A page damaged on its way back: refused, paging off, the same result.
  // (The first gets may be misses, which carry no bytes to damage: the
  // first get that finds a page is damaged.)
  auto good = storage::NewMemoryPageStore();
  SolvePaged(*good);
  bool refused = false;
  for (int64_t n = 0; n < 32 && !refused; ++n) {
    storage::FaultPlan flip;
    flip.flip_bit_on_get_at = n;
    flip.flip_bit_index = 12345;
    storage::FaultInjectingPageStore flipping(*good, flip);
    SolvePaged(flipping, &pages);
    EXPECT_TRUE(SameBits(bits_, expected_)) << "damaged get " << n;
    refused = !pages->failure().empty();
  }
  EXPECT_TRUE(refused);
}

TEST(TransferPagesTest, RoundTripAndForeignKeys) {
  auto store = storage::NewMemoryPageStore();
  storage::PagedStore paged(*store);
  TransferPages pages(paged, 2 << 20);
  const std::vector<PagedTransfer> children = {{11, 22, 0.25f, 0.5f, 700, 0}, {33, 44, 1e-7f, 1.f, 9, 1}};
  pages.Write(1, 2, children);
  pages.Commit();
  std::vector<PagedTransfer> out;
  ASSERT_TRUE(pages.Find(1, 2, out));
  ASSERT_EQ(out.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(out[i].receiver_key, children[i].receiver_key);
    EXPECT_EQ(out[i].emitter_key, children[i].emitter_key);
    EXPECT_EQ(out[i].unoccluded, children[i].unoccluded);
    EXPECT_EQ(out[i].visibility, children[i].visibility);
    EXPECT_EQ(out[i].cost, children[i].cost);
    EXPECT_EQ(out[i].must_refine, children[i].must_refine);
  }
  EXPECT_FALSE(pages.Find(2, 1, out));  // the reverse link is another link
  EXPECT_FALSE(pages.Find(1, 3, out));
  EXPECT_TRUE(pages.enabled());
}

}  // namespace
}  // namespace hrad
