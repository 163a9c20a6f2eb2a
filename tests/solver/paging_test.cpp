// Link branches out of core (solver/transfer_pages.h): a solve that logs
// its evaluated transfers and reads them back in the next shot gives the
// in-core radiosity bit for bit with fewer rays; a store that fails turns
// paging off and the result stays the same; the log gives a transfer back
// only at the position that wrote it, and only for its own two ends.
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "scene/procedural.h"
#include "solver/shooting_solver.h"
#include "solution_bits.h"
#include "solver/transfer_pages.h"
#include "transport/transfer.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

namespace fs = std::filesystem;

// A folder of its own, removed at the end.
class Folder {
 public:
  explicit Folder(const std::string& name)
      : path_(fs::temp_directory_path() / ("hrad_paging_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~Folder() { fs::remove_all(path_); }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

class PagingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = MakeCornellBox();
    ASSERT_TRUE(ValidateScene(scene_, "cornell").ok());
    options_.algorithm = Algorithm::kShoot;
    options_.memory_budget_bytes = 400'000;  // links below a cut-off, evaluated again each shot
    options_.page_branches = true;           // the log's share off the budget, with or without pages
    auto v = Visibility::Build(scene_);
    ASSERT_TRUE(v.ok());
    visibility_ = std::move(*v);
    ShootingSolver in_core(scene_, *visibility_, options_);
    ASSERT_GT(in_core.paging_reserve_bytes(), 0u);
    ASSERT_TRUE(in_core.Run(in_core_stats_, {}).ok());
    ASSERT_GE(in_core_stats_.cutoff_depth, 0) << "the budget must bind for links to leave memory";
    expected_ = RadiosityBits(in_core);
  }

  // Solves with the log's files in `folder`; returns the solver's stats.
  SolveStats SolvePaged(const std::string& folder, TransferPages** pages_out = nullptr, uint64_t max_file_bytes = 0,
                        const SolveCallbacks& callbacks = {}) {
    ShootingSolver solver(scene_, *visibility_, options_);
    reserve_ = solver.paging_reserve_bytes();
    pages_ = std::make_unique<TransferPages>(folder, reserve_, max_file_bytes);
    if (pages_out) *pages_out = pages_.get();
    solver.set_pages(pages_.get());
    SolveStats s;
    EXPECT_TRUE(solver.Run(s, callbacks).ok());
    bits_ = RadiosityBits(solver);
    return s;
  }

  Scene scene_;
  SolverOptions options_;
  std::unique_ptr<Visibility> visibility_;
  SolveStats in_core_stats_;
  std::vector<float> expected_, bits_;
  std::unique_ptr<TransferPages> pages_;
  size_t reserve_ = 0;
};

TEST_F(PagingTest, PagedSolveIsTheInCoreOneWithFewerRays) {
  Folder folder("paged");
  TransferPages* pages = nullptr;
  SolveStats s = SolvePaged(folder.str(), &pages);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_EQ(s.iterations, in_core_stats_.iterations);
  EXPECT_EQ(s.links, in_core_stats_.links);
  EXPECT_GT(pages->stats().pages_written, 0u);
  EXPECT_GT(pages->stats().hits, 0u);
  EXPECT_LE(pages->stats().hits, pages->stats().transfers_read);
  EXPECT_LT(s.rays, in_core_stats_.rays);
  EXPECT_TRUE(pages->failure().empty());
  EXPECT_EQ(pages->stats().full_shots, 0u);
  // Within its share of the budget, which the pools do without.
  EXPECT_GT(pages->stats().peak_bytes, 0u);
  EXPECT_LE(pages->stats().peak_bytes, reserve_);
  std::printf("log peak %llu of its %llu bytes\n", static_cast<unsigned long long>(pages->stats().peak_bytes),
              static_cast<unsigned long long>(reserve_));
  std::printf("in core %llu rays, paged %llu rays (%llu of %llu look-ups found, %llu pages written)\n",
              static_cast<unsigned long long>(in_core_stats_.rays), static_cast<unsigned long long>(s.rays),
              static_cast<unsigned long long>(pages->stats().hits),
              static_cast<unsigned long long>(pages->stats().lookups),
              static_cast<unsigned long long>(pages->stats().pages_written));
  EXPECT_GT(pages->storage_stats().stored_bytes_written, 0u);
  EXPECT_LT(pages->storage_stats().stored_bytes_written, pages->storage_stats().raw_bytes_written);
  // A second solve over the same folder (another solve's files) starts its
  // own log: the same bits and rays.
  SolveStats again = SolvePaged(folder.str(), &pages);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_EQ(again.rays, s.rays);
}

// Rays only where a link is gathered (SolverOptions::defer_visibility): a
// fresh link that will be refined casts none, one that needs its
// visibility later (gathered when its ends cannot split, or found in the
// cache or the log in a later shot) casts the rays it would have cast. The
// radiosity is that of the solve that casts them all, bit for bit, in core
// and under a budget with the log, with fewer rays.
TEST_F(PagingTest, DeferredVisibilityChangesNothingButTheRays) {
  SolverOptions eager = options_;
  eager.defer_visibility = false;
  for (const uint64_t budget : {uint64_t{0}, options_.memory_budget_bytes}) {
    eager.memory_budget_bytes = budget;
    SolverOptions deferred = eager;
    deferred.defer_visibility = true;
    ShootingSolver a(scene_, *visibility_, eager), b(scene_, *visibility_, deferred);
    Folder folder_a("eager" + std::to_string(budget)), folder_b("deferred" + std::to_string(budget));
    TransferPages pages_a(folder_a.str(), a.paging_reserve_bytes()), pages_b(folder_b.str(), b.paging_reserve_bytes());
    if (budget > 0) {
      a.set_pages(&pages_a);
      b.set_pages(&pages_b);
    }
    SolveStats sa, sb;
    ASSERT_TRUE(a.Run(sa, {}).ok());
    ASSERT_TRUE(b.Run(sb, {}).ok());
    EXPECT_TRUE(SameBits(RadiosityBits(a), RadiosityBits(b))) << "budget " << budget;
    EXPECT_EQ(sa.iterations, sb.iterations);
    EXPECT_EQ(sa.links, sb.links);
    EXPECT_LT(sb.rays, sa.rays) << "budget " << budget;
    if (budget > 0) {
      EXPECT_GT(pages_b.stats().hits, 0u);
    }
    std::printf("budget %llu: %llu rays cast all, %llu deferred\n", static_cast<unsigned long long>(budget),
                static_cast<unsigned long long>(sa.rays), static_cast<unsigned long long>(sb.rays));
  }
}

// The evaluator's half of it: a deferred visibility, found later, is the
// one Evaluate() gives, for surfaces and clusters, in either direction.
TEST_F(PagingTest, ADeferredVisibilityIsTheEvaluatedOne) {
  Hierarchy hierarchy(scene_);
  TransferOptions o;
  o.visibility_samples = 4;
  TransferEvaluator evaluator(hierarchy, visibility_.get(), o);
  int deferred = 0;
  std::vector<NodeId> nodes;
  for (uint32_t p = 0; p < scene_.polygon_count(); ++p) nodes.push_back(NodeId::Element(p));
  for (uint32_t c = 0; c < hierarchy.cluster_count(); ++c) nodes.push_back(NodeId::Cluster(c));
  for (NodeId r : nodes) {
    for (NodeId e : nodes) {
      if (r == e) continue;
      if (!r.is_cluster() && !e.is_cluster() && evaluator.FacesAway(r.index(), e.index())) continue;
      const Transfer full = evaluator.Evaluate(r, e);
      const Transfer lazy = evaluator.EvaluateDeferringVisibility(r, e);
      EXPECT_EQ(lazy.rays, 0u);
      EXPECT_EQ(std::memcmp(&full.unoccluded, &lazy.unoccluded, sizeof(float)), 0);
      EXPECT_EQ(full.must_refine, lazy.must_refine);
      if (lazy.visibility != TransferEvaluator::kDeferredVisibility) {
        EXPECT_EQ(full.rays, 0u);  // nothing to see: no ray either way
        EXPECT_EQ(lazy.visibility, full.visibility);
        continue;
      }
      ++deferred;
      uint32_t rays = 0;
      const float found = evaluator.DeferredVisibility(r, e, &rays);
      EXPECT_EQ(std::memcmp(&found, &full.visibility, sizeof(float)), 0);
      EXPECT_EQ(rays, full.rays);
    }
  }
  EXPECT_GT(deferred, 100);
}

TEST_F(PagingTest, AFullOrFailingFileKeepsTheResult) {
  // Full: each file may hold 4 KB. Each shot logs what fits; paging goes on.
  Folder full("full");
  TransferPages* pages = nullptr;
  SolvePaged(full.str(), &pages, 4'000);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_TRUE(pages->enabled());
  EXPECT_TRUE(pages->failure().empty());
  EXPECT_GT(pages->stats().full_shots, 0u);
  EXPECT_GT(pages->stats().pages_written, 0u);
  EXPECT_GT(pages->stats().hits, 0u);
  EXPECT_LE(fs::file_size(full.str() + "/transfers.0"), 4'000u);

  // Damaged on the disk after the second shot: the page read back is
  // refused, paging stops, the result is the same.
  Folder damaged("damaged");
  SolveCallbacks damage;
  damage.on_iteration = [&](const IterationReport& r) {
    if (r.iteration != 2) return;
    for (int k = 0; k < 2; ++k) {
      const std::string f = damaged.str() + "/transfers." + std::to_string(k);
      if (fs::file_size(f) < 200) continue;
      std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
      io.seekg(100);
      char c = 0;
      io.get(c);
      io.seekp(100);
      io.put(static_cast<char>(c ^ 0x10));
    }
  };
  SolvePaged(damaged.str(), &pages, 0, damage);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_FALSE(pages->enabled());
  EXPECT_NE(pages->failure().find("checksum"), std::string::npos) << pages->failure();

  // A folder that does not exist: no files, paging off from the start.
  SolvePaged(damaged.str() + "/missing", &pages);
  EXPECT_TRUE(SameBits(bits_, expected_));
  EXPECT_FALSE(pages->enabled());
  EXPECT_NE(pages->failure().find("cannot create"), std::string::npos) << pages->failure();
}

TEST(TransferPagesTest, TheNextShotFindsEachTransferAtItsOwnPosition) {
  Folder folder("shots");
  TransferPages pages(folder.str(), 1 << 20);
  const PagedTransfer a{11, 22, 0.25f, 0.5f, 700, 0, 0x81, 0x3C}, b{33, 44, 1e-7f, 1.f, 9, 1}, c{33, 45, 2.f, 0.f, 40, 0},
      cheap{55, 66, 1.f, 1.f, TransferPages::kMinCost - 1, 0};
  pages.BeginShot();
  pages.Enter(0);
  EXPECT_EQ(pages.Find(11, 22), nullptr);  // nothing logged before the first shot
  pages.Record(a);
  pages.Enter(1);
  pages.Record(b);
  pages.Record(cheap);  // evaluated again rather than logged
  pages.Enter(3);
  pages.Record(c);
  pages.Commit();
  EXPECT_GT(pages.stats().pages_written, 0u);

  pages.BeginShot();
  pages.Enter(0);
  const PagedTransfer* t = pages.Find(11, 22);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->unoccluded, a.unoccluded);
  EXPECT_EQ(t->visibility, a.visibility);
  EXPECT_EQ(t->cost, a.cost);
  EXPECT_EQ(t->must_refine, a.must_refine);
  EXPECT_EQ(t->receiver_seen, a.receiver_seen);  // what its rays saw at each cluster end
  EXPECT_EQ(t->emitter_seen, a.emitter_seen);
  EXPECT_EQ(pages.Find(22, 11), nullptr);  // the reverse link is another link
  EXPECT_EQ(pages.Find(33, 44), nullptr);  // logged at another position
  pages.Record(*t);                        // found again: logged for the shot after
  pages.Enter(2);                          // position 1 passed over unasked
  EXPECT_EQ(pages.Find(33, 44), nullptr);
  pages.Enter(3);
  t = pages.Find(33, 45);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->visibility, 0.f);
  EXPECT_EQ(pages.Find(55, 66), nullptr);
  pages.Commit();

  // The third shot sees only what the second logged.
  pages.BeginShot();
  pages.Enter(0);
  EXPECT_NE(pages.Find(11, 22), nullptr);
  pages.Enter(3);
  EXPECT_EQ(pages.Find(33, 45), nullptr);
  EXPECT_TRUE(pages.enabled());
  EXPECT_TRUE(pages.failure().empty());
}

TEST(TransferPagesTest, AGroupPastItsLimitKeepsItsFirstEntries) {
  Folder folder("limit");
  TransferPages pages(folder.str(), 0);  // the least reserve: the smallest pages and group
  const size_t n = 3 * pages.group_limit() + pages.page_entries() + 7;
  pages.BeginShot();
  pages.Enter(5);
  for (size_t i = 0; i < n; ++i) pages.Record({i, i + 1, 0.5f, 1.f, 100, 0});
  pages.Enter(6);
  pages.Record({7, 7, 0.5f, 1.f, 100, 0});
  pages.Commit();
  EXPECT_GE(pages.stats().pages_written, n / pages.page_entries());
  pages.BeginShot();
  pages.Enter(5);
  size_t found = 0;
  for (size_t i = 0; i < n; ++i) found += pages.Find(i, i + 1) != nullptr;
  EXPECT_EQ(found, pages.group_limit());
  EXPECT_NE(pages.Find(0, 1), nullptr);
  EXPECT_EQ(pages.Find(n - 1, n), nullptr);
  pages.Enter(6);
  EXPECT_NE(pages.Find(7, 7), nullptr);  // past the long group's pages
}

TEST(TransferPagesTest, APageWhoseSizeDoesNotMatchItsCountIsRefused) {
  std::vector<TransferPages::Entry> entries(3);
  for (uint32_t i = 0; i < 3; ++i) entries[i] = {i, {i, i + 10, 0.5f, 1.f, 50, 1}};
  std::vector<uint8_t> bytes;
  TransferPages::Encode(entries, bytes);
  std::vector<TransferPages::Entry> back;
  ASSERT_TRUE(TransferPages::Decode(bytes, back));
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].position, 2u);
  EXPECT_EQ(back[2].t.emitter_key, 12u);
  EXPECT_EQ(back[2].t.must_refine, 1);
  std::vector<uint8_t> cut(bytes.begin(), bytes.end() - 1);
  EXPECT_FALSE(TransferPages::Decode(cut, back));
  std::vector<uint8_t> lying = bytes;
  lying[0] = 4;  // the count says 4
  EXPECT_FALSE(TransferPages::Decode(lying, back));
  EXPECT_FALSE(TransferPages::Decode({1, 0}, back));
}

}  // namespace
}  // namespace hrad
