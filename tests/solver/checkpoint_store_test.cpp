// Checkpoints through real and failing stores: a full disk or a failed
// commit stops the solve with a clear error and leaves a store that
// resumes to the uninterrupted result; a full LMDB map is grown and the
// transaction redone without the solve noticing; a damaged page is refused
// on resume.
#include <unistd.h>
#include <cstring>
#include <filesystem>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "scene/procedural.h"
#include "solver/hrc_solver.h"
#include "solver/shooting_solver.h"
#include "solution_bits.h"
#include "solver/solve_identity.h"
#include "solver/store_checkpointer.h"
#include "storage/fault_injecting_page_store.h"
#include "storage/lmdb_page_store.h"
#include "storage/memory_page_store.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

class CheckpointStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = MakeCornellBox();
    ASSERT_TRUE(ValidateScene(scene_, "cornell").ok());
    options_.algorithm = Algorithm::kShoot;
    options_.memory_budget_bytes = 300'000;
    auto v = Visibility::Build(scene_);
    ASSERT_TRUE(v.ok());
    visibility_ = std::move(*v);
    ShootingSolver whole(scene_, *visibility_, options_);
    SolveStats s;
    ASSERT_TRUE(whole.Run(s, {}).ok());
    expected_ = RadiosityBits(whole);
    iterations_ = s.iterations;
  }

  std::unique_ptr<StoreCheckpointer> Checkpointer(storage::PageStore& store) {
    auto c = StoreCheckpointer::Over(store);
    EXPECT_TRUE(c.ok()) << c.status().message();
    if (!c.ok()) return nullptr;
    (*c)->SetIdentity(SceneFingerprint(scene_), OptionsFingerprint(options_), "test", 0.0);
    return std::move(*c);
  }

  // Resumes from `store` and expects the uninterrupted result; returns the
  // iteration it resumed from.
  int64_t ResumeAndCompare(storage::PageStore& store) {
    auto c = Checkpointer(store);
    if (!c) return -1;
    auto header = c->Header();
    EXPECT_TRUE(header.ok() && header->has_value());
    if (!header.ok() || !header->has_value()) return -1;
    ShootingSolver solver(scene_, *visibility_, options_);
    Status st = c->Resume(**header, [&](ByteSource& source) { return solver.LoadState(source); });
    EXPECT_TRUE(st.ok()) << st.message();
    SolveStats s;
    EXPECT_TRUE(solver.Run(s, {}, c.get()).ok());
    EXPECT_EQ(s.iterations, iterations_);
    const std::vector<float> bits = RadiosityBits(solver);
    EXPECT_TRUE(bits.size() == expected_.size() &&
                std::memcmp(bits.data(), expected_.data(), bits.size() * sizeof(float)) == 0);
    return (*header)->iteration;
  }

  Scene scene_;
  SolverOptions options_;
  std::unique_ptr<Visibility> visibility_;
  std::vector<float> expected_;
  int iterations_ = 0;
};

TEST_F(CheckpointStoreTest, FullDiskStopsTheSolveAndTheStoreResumes) {
  // How many bytes a whole run puts.
  auto probe_base = storage::NewMemoryPageStore();
  storage::FaultInjectingPageStore probe(*probe_base, {});
  {
    auto c = Checkpointer(probe);
    ShootingSolver solver(scene_, *visibility_, options_);
    SolveStats s;
    ASSERT_TRUE(solver.Run(s, {}, c.get()).ok());
  }
  ASSERT_GE(iterations_, 4);
  for (double share : {0.3, 0.6}) {
    auto base = storage::NewMemoryPageStore();
    storage::FaultPlan plan;
    plan.disk_full_after_bytes = static_cast<int64_t>(share * static_cast<double>(probe.bytes_put()));
    storage::FaultInjectingPageStore full(*base, plan);
    auto c = Checkpointer(full);
    ShootingSolver solver(scene_, *visibility_, options_);
    SolveStats s;
    Status st = solver.Run(s, {}, c.get());
    ASSERT_EQ(st.code(), StatusCode::kNoSpace) << st.message();
    EXPECT_NE(st.message().find("checkpoint of iteration"), std::string::npos) << st.message();
    EXPECT_LT(solver.progress().iterations, iterations_);
    const int64_t from = ResumeAndCompare(*base);
    EXPECT_GE(from, 1);
    EXPECT_LT(from, solver.progress().iterations);  // the failed one was not committed
  }
}

TEST_F(CheckpointStoreTest, FailedCommitLeavesTheLastCheckpoint) {
  auto base = storage::NewMemoryPageStore();
  storage::FaultPlan plan;
  plan.fail_commit_at = 3;  // the identity page is commit 0 of a fresh store
  storage::FaultInjectingPageStore failing(*base, plan);
  auto c = Checkpointer(failing);
  ShootingSolver solver(scene_, *visibility_, options_);
  SolveStats s;
  ASSERT_FALSE(solver.Run(s, {}, c.get()).ok());
  EXPECT_EQ(ResumeAndCompare(*base), solver.progress().iterations - 1);
}

// A store that had to grow answers Retry: the checkpoint is written again
// and the solve goes on as if nothing happened.
TEST_F(CheckpointStoreTest, MapFullIsRedoneTransparently) {
  auto base = storage::NewMemoryPageStore();
  storage::FaultPlan plan;
  plan.fail_put_at = 5;
  plan.put_failure = StatusCode::kRetry;
  storage::FaultInjectingPageStore growing(*base, plan);
  auto c = Checkpointer(growing);
  ShootingSolver solver(scene_, *visibility_, options_);
  SolveStats s;
  Status st = solver.Run(s, {}, c.get());
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(c->checkpoints(), static_cast<uint64_t>(iterations_));
  const std::vector<float> bits = RadiosityBits(solver);
  EXPECT_EQ(std::memcmp(bits.data(), expected_.data(), bits.size() * sizeof(float)), 0);
}

TEST_F(CheckpointStoreTest, DamagedPageIsRefusedOnResume) {
  auto base = storage::NewMemoryPageStore();
  {
    auto c = Checkpointer(*base);
    ShootingSolver solver(scene_, *visibility_, options_);
    SolveStats s;
    ASSERT_TRUE(solver.Run(s, {}, c.get()).ok());
  }
  // Gets 0 and 1 read the identity page and the header, 2 the state's
  // first page (Cornell's state fits in one).
  for (int get = 0; get < 3; ++get) {
    storage::FaultPlan plan;
    plan.flip_bit_on_get_at = get;
    plan.flip_bit_index = 977 * static_cast<uint64_t>(get + 1);
    storage::FaultInjectingPageStore flipping(*base, plan);
    auto c = StoreCheckpointer::Over(flipping);
    if (!c.ok()) {  // the identity page itself was damaged
      EXPECT_EQ(c.status().code(), StatusCode::kCorrupt) << c.status().message();
      continue;
    }
    (*c)->SetIdentity(SceneFingerprint(scene_), OptionsFingerprint(options_), "test", 0.0);
    auto header = (*c)->Header();
    if (!header.ok()) {
      EXPECT_EQ(header.status().code(), StatusCode::kCorrupt) << header.status().message();
      continue;
    }
    ASSERT_TRUE(header->has_value());
    ShootingSolver solver(scene_, *visibility_, options_);
    Status st = (*c)->Resume(**header, [&](ByteSource& source) { return solver.LoadState(source); });
    ASSERT_GT(flipping.gets(), get);  // the damaged read happened
    EXPECT_EQ(st.code(), StatusCode::kCorrupt) << "get " << get << ": " << st.message();
  }
}

// The real store: a map of 1 MiB grows as the checkpoints need; a map
// that may not grow enough gives NoSpace, and the store reopened resumes.
// The standard solver on the Cornell box at 1e-4: its state (all its
// links) is several MiB, more than the smallest map.
TEST(CheckpointLmdbTest, MapGrowsAndAFullMapResumes) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  SolverOptions options;
  options.epsilon = 1e-4;
  auto bits = [](const HrcSolver& solver) {
    const auto& b = solver.state().element_radiosity;
    return std::vector<uint8_t>(reinterpret_cast<const uint8_t*>(b.data()),
                                reinterpret_cast<const uint8_t*>(b.data() + b.size()));
  };
  auto checkpointer = [&](storage::PageStore& store) {
    auto c = StoreCheckpointer::Over(store);
    EXPECT_TRUE(c.ok()) << c.status().message();
    (*c)->SetIdentity(SceneFingerprint(scene), OptionsFingerprint(options), "test", 0.0);
    return std::move(*c);
  };
  HrcSolver whole(scene, **visibility, options);
  SolveStats whole_stats;
  ASSERT_TRUE(whole.Run(whole_stats, {}).ok());

  const auto dir = std::filesystem::temp_directory_path() / ("hrad_checkpoint_lmdb_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  storage::LmdbOptions small;
  small.initial_map_bytes = 1 << 20;
  {
    auto store = storage::OpenLmdbPageStore(dir.string(), small);
    ASSERT_TRUE(store.ok()) << store.status().message();
    auto c = checkpointer(**store);
    HrcSolver solver(scene, **visibility, options);
    SolveStats s;
    Status st = solver.Run(s, {}, c.get());
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_EQ(c->checkpoints(), static_cast<uint64_t>(whole_stats.iterations));
    EXPECT_GT(c->store_bytes(), uint64_t{1} << 20);  // it grew
    std::printf("store %llu bytes, %llu stored in all\n", static_cast<unsigned long long>(c->store_bytes()),
                static_cast<unsigned long long>(c->stats().stored_bytes_written));
    EXPECT_EQ(bits(solver), bits(whole));
  }
  std::filesystem::remove_all(dir);
  storage::LmdbOptions capped = small;
  capped.max_map_bytes = 1 << 20;  // the least a store takes
  {
    auto store = storage::OpenLmdbPageStore(dir.string(), capped);
    ASSERT_TRUE(store.ok()) << store.status().message();
    auto c = checkpointer(**store);
    HrcSolver solver(scene, **visibility, options);
    SolveStats s;
    Status st = solver.Run(s, {}, c.get());
    ASSERT_EQ(st.code(), StatusCode::kNoSpace) << st.message();
    EXPECT_GE(c->checkpoints(), 1u) << "the capped map held no checkpoint: make it larger";
  }
  auto reopened = storage::OpenLmdbPageStore(dir.string());
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  auto c = checkpointer(**reopened);
  auto header = c->Header();
  ASSERT_TRUE(header.ok() && header->has_value()) << header.status().message();
  HrcSolver resumed(scene, **visibility, options);
  Status st = c->Resume(**header, [&](ByteSource& source) { return resumed.LoadState(source); });
  ASSERT_TRUE(st.ok()) << st.message();
  SolveStats s;
  ASSERT_TRUE(resumed.Run(s, {}, c.get()).ok());
  EXPECT_EQ(s.iterations, whole_stats.iterations);
  EXPECT_EQ(bits(resumed), bits(whole));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hrad
