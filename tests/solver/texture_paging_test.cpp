// The radiosity textures out of core (solver/texture_pager.h): a solve
// whose texture chunks leave memory and come back gives the in-core
// radiosity bit for bit; so does a checkpoint of it read back into a fresh
// solver; a store that fails on write keeps the chunks in memory with the
// same result; a chunk damaged in the store ends the solve with an error
// naming it; and under a budget, Solve() pages where it saves memory.
#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "hrad/solver.h"
#include "output/lit_scene_writer.h"
#include "scene/procedural.h"
#include "scene/scene_sink.h"
#include "solution_bits.h"
#include "solver/shooting_solver.h"
#include "solver/scratch_store.h"
#include "solver/texture_pager.h"
#include "solver/texture_solution.h"
#include "storage/fault_injecting_page_store.h"
#include "storage/lmdb_page_store.h"
#include "storage/memory_page_store.h"
#include "util/state_archive.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

constexpr int kIterations = 3;

// A row of `rooms` furnished rooms (about 4 K polygons each), validated.
Scene* MakeRooms(uint32_t rooms) {
  SceneCollector collector;
  HallParams params;
  params.rooms_x = rooms;
  params.rooms_z = 1;
  EXPECT_TRUE(GenerateHall(params, collector).ok());
  auto* scene = new Scene(collector.scene());
  EXPECT_TRUE(ValidateScene(*scene, "rooms").ok());
  return scene;
}

class TexturePagingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = MakeRooms(3);  // about 12 K polygons, 12 chunks
    ASSERT_GT(scene_->polygon_count(), 8u * RadiosityTextures::kPolygonsPerChunk);
    auto v = Visibility::Build(*scene_);
    ASSERT_TRUE(v.ok());
    visibility_ = v->release();
    options_.algorithm = Algorithm::kShoot;
    options_.max_iterations = kIterations;
    ShootingSolver in_core(*scene_, *visibility_, options_);
    for (int i = 0; i < kIterations; ++i) in_core.Iterate();
    expected_ = new std::vector<float>(RadiosityBits(in_core));
    ASSERT_TRUE(in_core.FinishSolve().ok());
    expected_solution_ = MakeTextureSolution(in_core.TakeHierarchy(), in_core.TakeTextures()).release();
  }
  static void TearDownTestSuite() {
    delete hall_;
    delete expected_;
    delete expected_solution_;
    delete visibility_;
    delete scene_;
  }

  // Four chunks' worth of root nodes: most chunks are out at any time.
  static uint64_t SmallCap() { return 4 * RadiosityTextures::kPolygonsPerChunk * RadiosityTextures::kBytesPerNode; }
  // The largest chunk of a solver whose chunks are all in memory.
  static uint64_t LargestChunk(const ShootingSolver& solver) {
    uint64_t most = 0;
    for (uint32_t c = 0; c < solver.textures().chunk_count(); ++c)
      most = std::max<uint64_t>(most, solver.textures().ChunkBytes(c));
    return most;
  }

  // For Solve(), which pages only where it saves memory: eight rooms,
  // about 32 K polygons (the three rooms' textures, 0.5 MB, are less than
  // what paging them keeps in memory).
  static const Scene& Hall() {
    if (!hall_) hall_ = MakeRooms(8);
    return *hall_;
  }
  static SolverOptions HallOptions() {
    SolverOptions options = options_;
    options.max_iterations = 2;
    // The textures' quarter of what the clusters (1.06 MB) leave: 0.5 MiB of their 1.4 MB.
    options.memory_budget_bytes = 3 << 20;
    return options;
  }

  static Scene* scene_;
  static Scene* hall_;
  static Visibility* visibility_;
  static SolverOptions options_;
  static std::vector<float>* expected_;
  static Solution* expected_solution_;  // of the in-core solve, for the leaves
};

Scene* TexturePagingTest::scene_ = nullptr;
Scene* TexturePagingTest::hall_ = nullptr;
Visibility* TexturePagingTest::visibility_ = nullptr;
SolverOptions TexturePagingTest::options_;
std::vector<float>* TexturePagingTest::expected_ = nullptr;
Solution* TexturePagingTest::expected_solution_ = nullptr;

TEST_F(TexturePagingTest, PagedTexturesGiveTheInCoreRadiosity) {
  auto store = storage::NewMemoryPageStore();
  storage::PagedStore paged(*store);
  ShootingSolver solver(*scene_, *visibility_, options_);
  solver.PageTextures(paged, SmallCap(), 1 << 20);
  for (int i = 0; i < kIterations; ++i) solver.Iterate();
  const TexturePager& pager = *solver.texture_pager();
  EXPECT_TRUE(pager.failure().empty()) << pager.failure();
  EXPECT_GT(pager.chunks_written(), 16u);
  EXPECT_GT(solver.textures().chunks_loaded(), 16u);
  EXPECT_LT(solver.textures().resident_bytes(), solver.textures().bytes());
  const uint64_t peak = pager.resident_peak_bytes();
  std::printf("%llu chunks read back, %llu written, resident peak %llu bytes (cap %llu)\n",
              static_cast<unsigned long long>(solver.textures().chunks_loaded()),
              static_cast<unsigned long long>(pager.chunks_written()),
              static_cast<unsigned long long>(pager.resident_peak_bytes()),
              static_cast<unsigned long long>(SmallCap()));
  ASSERT_TRUE(solver.FinishSolve().ok());
  EXPECT_EQ(solver.texture_pager(), nullptr);
  EXPECT_TRUE(SameBits(RadiosityBits(solver), *expected_));
  // The chunks in memory stay within the cap, the one being made resident
  // and the one kept (Balance measures before it evicts).
  EXPECT_LE(peak, SmallCap() + 2 * LargestChunk(solver));
}

// The shot cache (the unshot values of emitters past their roots): the
// same bits as in core, with the cache's hits in place of chunks read back
// for an emitter's value; without it (share 0) more chunks come back.
TEST_F(TexturePagingTest, TheShotCacheReadsFewerChunksBackForTheSameBits) {
  uint64_t loaded[2] = {0, 0};
  for (int with_cache = 0; with_cache < 2; ++with_cache) {
    auto store = storage::NewMemoryPageStore();
    storage::PagedStore paged(*store);
    ShootingSolver solver(*scene_, *visibility_, options_);
    const uint64_t cap = with_cache ? SmallCap() * 9 / 8 : SmallCap();  // the chunks get SmallCap() either way
    solver.PageTextures(paged, cap, 1 << 20, EvictionPolicy::kLeastRecentlyUsed,
                        with_cache ? TexturePager::kShotCacheShare : 0.0);
    for (int i = 0; i < kIterations; ++i) solver.Iterate();
    EXPECT_TRUE(solver.texture_pager()->failure().empty());
    if (with_cache) {
      EXPECT_GT(solver.textures().shot_cache_hits(), 1000u);
      EXPECT_GT(solver.textures().shot_cache_bytes(), 0u);
    } else {
      EXPECT_EQ(solver.textures().shot_cache_hits(), 0u);
    }
    loaded[with_cache] = solver.textures().chunks_loaded();
    ASSERT_TRUE(solver.FinishSolve().ok());
    EXPECT_TRUE(SameBits(RadiosityBits(solver), *expected_)) << "shot cache " << with_cache;
  }
  std::printf("chunks read back: %llu without the shot cache, %llu with\n",
              static_cast<unsigned long long>(loaded[0]), static_cast<unsigned long long>(loaded[1]));
  EXPECT_LT(loaded[1], loaded[0]);
}

// Every leaf of a solution, as floats, in ForEachLeaf's order.
std::vector<float> LeafBits(const Solution& solution) {
  std::vector<float> bits;
  solution.ForEachLeaf([&](const LeafPatch& leaf) {
    bits.push_back(static_cast<float>(leaf.polygon));
    for (int i = 0; i < 3; ++i) bits.insert(bits.end(), {leaf.radiosity[i], leaf.irradiance[i]});
    bits.push_back(leaf.area);
    for (const glm::vec3& c : leaf.corners) bits.insert(bits.end(), {c.x, c.y, c.z});
  });
  return bits;
}

// A paged solve's textures stay paged in its solution, for the output:
// the leaves are the in-core solve's bit for bit, each walk over them
// reads the chunks back from the store, and the cap holds (a second walk
// reads them again: the first evicted them).
TEST_F(TexturePagingTest, ASolutionKeepsItsTexturesPagedForTheOutput) {
  const std::vector<float> expected = LeafBits(*expected_solution_);

  std::unique_ptr<ScratchStore> store = ScratchStore::Make("hrad-test-textures-");
  ASSERT_NE(store, nullptr);
  ScratchStore* raw = store.get();
  ShootingSolver solver(*scene_, *visibility_, options_);
  solver.PageTextures(store->paged(), SmallCap(), 1 << 20);
  for (int i = 0; i < kIterations; ++i) solver.Iterate();
  const uint32_t chunks = solver.textures().chunk_count();
  uint32_t stored = 0;
  for (uint32_t c = 0; c < chunks; ++c) stored += solver.textures().IsResident(c) ? 0 : 1;
  ASSERT_GT(stored, chunks / 2);
  ASSERT_TRUE(solver.FinishSolve(ShootingSolver::Textures::kKeepPaged).ok());
  const uint64_t reads_at_end = raw->paged().stats().pages_read;
  auto solution = MakeTextureSolution(solver.TakeHierarchy(), solver.TakeTextures(), {}, {},
                                      {std::move(store), SmallCap(), 1 << 20});
  EXPECT_EQ(raw->paged().stats().pages_read, reads_at_end);  // nothing read until a walk
  EXPECT_TRUE(SameBits(LeafBits(*solution), expected));
  const uint64_t first_walk = raw->paged().stats().pages_read - reads_at_end;
  EXPECT_GE(first_walk, stored);
  EXPECT_TRUE(SameBits(LeafBits(*solution), expected));
  const uint64_t second_walk = raw->paged().stats().pages_read - reads_at_end - first_walk;
  EXPECT_GT(second_walk, chunks / 2);
  EXPECT_EQ(solution->RadiosityAt(0, 0.25f, 0.25f), expected_solution_->RadiosityAt(0, 0.25f, 0.25f));

  // Chunks that cannot be read back while the lit scene is written: an
  // error naming the file and the chunk, and what the file held is kept.
  const std::string path =
      (std::filesystem::temp_directory_path() / ("hrad_paged_output_" + std::to_string(::getpid()) + ".glb")).string();
  { std::ofstream(path) << "before"; }
  ASSERT_TRUE(raw->paged().BeginWrite(0).ok());
  for (uint32_t c = 0; c < chunks; ++c) ASSERT_TRUE(raw->paged().Erase(storage::PageKind::kChunk, c).ok());
  ASSERT_TRUE(raw->paged().Commit().ok());
  const Status written = WriteLitScene(*scene_, *solution, path);
  EXPECT_FALSE(written.ok());
  EXPECT_NE(written.message().find(path), std::string::npos) << written.message();
  EXPECT_NE(written.message().find("is missing"), std::string::npos) << written.message();
  std::string kept;
  std::getline(std::ifstream(path), kept);
  EXPECT_EQ(kept, "before");
  std::filesystem::remove(path);
}

TEST_F(TexturePagingTest, LmdbStoreAndTheOtherPolicyGiveTheSameBits) {
  const std::string folder = (std::filesystem::temp_directory_path() / ("hrad_texture_paging_lmdb_" + std::to_string(::getpid()))).string();
  std::filesystem::remove_all(folder);
  auto store = storage::OpenLmdbPageStore(folder, {});
  ASSERT_TRUE(store.ok()) << store.status().message();
  storage::PagedStore paged(**store);
  for (EvictionPolicy policy : {EvictionPolicy::kLeastRecentlyUsed, EvictionPolicy::kOldestLoaded}) {
    ShootingSolver solver(*scene_, *visibility_, options_);
    solver.PageTextures(paged, SmallCap(), 1 << 20, policy);
    for (int i = 0; i < kIterations; ++i) solver.Iterate();
    EXPECT_GT(solver.textures().chunks_loaded(), 0u);
    ASSERT_TRUE(solver.FinishSolve().ok());
    EXPECT_TRUE(SameBits(RadiosityBits(solver), *expected_)) << static_cast<int>(policy);
  }
  store->reset();
  std::filesystem::remove_all(folder);
}

TEST_F(TexturePagingTest, ACheckpointOfAPagedSolveResumesBitForBit) {
  auto store = storage::NewMemoryPageStore();
  storage::PagedStore paged(*store);
  MemoryBytes state;
  {
    ShootingSolver first(*scene_, *visibility_, options_);
    first.PageTextures(paged, SmallCap(), 1 << 20);
    first.Iterate();
    first.Iterate();
    ASSERT_TRUE(first.SaveState(state).ok());  // stored chunks are read back into the stream
  }
  auto other = storage::NewMemoryPageStore();  // the store of the run that was killed is gone
  storage::PagedStore other_paged(*other);
  ShootingSolver resumed(*scene_, *visibility_, options_);
  resumed.PageTextures(other_paged, SmallCap(), 1 << 20);
  ASSERT_TRUE(resumed.LoadState(state).ok());
  EXPECT_LE(resumed.textures().resident_bytes(), SmallCap());  // loading evicts as it goes
  resumed.Iterate();
  ASSERT_TRUE(resumed.FinishSolve().ok());
  EXPECT_TRUE(SameBits(RadiosityBits(resumed), *expected_));
}

TEST_F(TexturePagingTest, AStoreThatFailsKeepsTheChunksInMemory) {
  for (bool disk_full : {false, true}) {
    auto base = storage::NewMemoryPageStore();
    storage::FaultPlan plan;
    if (disk_full) {
      plan.disk_full_after_bytes = 200'000;
    } else {
      plan.fail_commit_at = 3;
    }
    storage::FaultInjectingPageStore faulty(*base, plan);
    storage::PagedStore paged(faulty);
    ShootingSolver solver(*scene_, *visibility_, options_);
    solver.PageTextures(paged, SmallCap(), 1 << 20);
    for (int i = 0; i < kIterations; ++i) solver.Iterate();
    const TexturePager& pager = *solver.texture_pager();
    EXPECT_FALSE(pager.enabled());
    EXPECT_NE(pager.failure().find("the solve goes on in core"), std::string::npos) << pager.failure();
    ASSERT_TRUE(solver.FinishSolve().ok());
    EXPECT_TRUE(SameBits(RadiosityBits(solver), *expected_)) << "disk full " << disk_full;
  }
}

TEST_F(TexturePagingTest, ADamagedChunkEndsTheSolveWithAnError) {
  for (bool truncate : {false, true}) {
    auto base = storage::NewMemoryPageStore();
    storage::FaultPlan plan;
    if (truncate) {
      plan.truncate_on_get_at = 5;
    } else {
      plan.flip_bit_on_get_at = 5;
      plan.flip_bit_index = 12345;
    }
    storage::FaultInjectingPageStore faulty(*base, plan);
    storage::PagedStore paged(faulty);
    ShootingSolver solver(*scene_, *visibility_, options_);
    solver.PageTextures(paged, SmallCap(), 1 << 20);
    SolveStats stats;
    const Status s = solver.Run(stats, {});
    EXPECT_EQ(s.code(), StatusCode::kIoError) << s.message();
    EXPECT_NE(s.message().find("chunk"), std::string::npos) << s.message();
  }
}

// Under a budget Solve() pages where it saves memory: the textures' share
// of the budget is less than all of them, so a budget that the in-core
// solve refuses (the roots alone do not fit) solves, with chunks read back,
// and reports the store's traffic as it goes.
TEST_F(TexturePagingTest, SolveUnderABudgetPagesWhereInCoreCannot) {
  SolverOptions options = HallOptions();
  SolveStats paged_stats, in_core_stats;
  IterationReport last;
  SolveCallbacks callbacks;
  callbacks.on_iteration = [&](const IterationReport& r) { last = r; };
  auto paged = Solve(Hall(), options, &paged_stats, callbacks);
  ASSERT_TRUE(paged.ok()) << paged.status().message();
  EXPECT_TRUE(paged_stats.paged_textures);
  // The iteration reports (--iteration-log) count the textures' store as
  // the statistics do: by the last iteration, every chunk written and read.
  EXPECT_EQ(last.store_pages_written, paged_stats.store_pages_written);
  EXPECT_EQ(last.store_pages_read, paged_stats.store_pages_read);
  EXPECT_GT(last.store_raw_bytes_written, last.store_stored_bytes_written);
  EXPECT_GT(paged_stats.texture_chunks_written, 0u);
  EXPECT_GT(paged_stats.texture_chunks_read, 0u);
  EXPECT_GT(paged_stats.texture_shot_cache_hits, 0u);
  EXPECT_GT(paged_stats.links, 0u);
  // The chunks in memory at their peak: less than a third of the textures.
  EXPECT_LT(paged_stats.texture_resident_peak_bytes,
            Hall().polygon_count() * RadiosityTextures::kBytesPerNode / 3);
  options.page_textures = false;
  auto in_core = Solve(Hall(), options, &in_core_stats);
  ASSERT_FALSE(in_core.ok());
  EXPECT_NE(in_core.status().message().find("is below what this scene takes before any link"), std::string::npos)
      << in_core.status().message();
  std::printf("budget 3 MiB, clusters %llu bytes: paged %llu links, %llu chunks read back, at most %llu bytes of chunks "
              "in memory\n",
              static_cast<unsigned long long>(paged_stats.mem_clusters_bytes), static_cast<unsigned long long>(paged_stats.links),
              static_cast<unsigned long long>(paged_stats.texture_chunks_read),
              static_cast<unsigned long long>(paged_stats.texture_resident_peak_bytes));
}

// Through Solve() with a run's store: checkpoints of a paged solve, and a
// resume from the last of them, give the radiosity of the solve without a
// store (the texture chunks' scratch store lives apart from the run's).
TEST_F(TexturePagingTest, SolveWithAStoreCheckpointsAndResumesAPagedSolve) {
  SolverOptions options = HallOptions();
  SolveStats plain_stats;
  auto plain = Solve(Hall(), options, &plain_stats);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  const std::string folder = (std::filesystem::temp_directory_path() / ("hrad_texture_paging_run_" + std::to_string(::getpid()))).string();
  std::filesystem::remove_all(folder);
  auto same_radiosity = [&](const Solution& a, const Solution& b) {
    for (uint32_t p = 0; p < Hall().polygon_count(); ++p)
      if (a.RadiosityAt(p, 0.25f, 0.25f) != b.RadiosityAt(p, 0.25f, 0.25f)) return false;
    return true;
  };
  CheckpointOptions checkpoint;
  checkpoint.store = folder;
  checkpoint.max_time_share = 0.0;  // after every iteration
  SolveStats stored_stats;
  auto stored = Solve(Hall(), options, &stored_stats, {}, checkpoint);
  ASSERT_TRUE(stored.ok()) << stored.status().message();
  EXPECT_TRUE(stored_stats.paged_textures);
  EXPECT_EQ(stored_stats.checkpoints, static_cast<uint64_t>(options.max_iterations));
  EXPECT_EQ(stored_stats.links, plain_stats.links);
  EXPECT_TRUE(same_radiosity(**plain, **stored));
  checkpoint.resume = true;
  SolveStats resumed_stats;
  auto resumed = Solve(Hall(), options, &resumed_stats, {}, checkpoint);
  ASSERT_TRUE(resumed.ok()) << resumed.status().message();
  EXPECT_EQ(resumed_stats.resumed_from_iteration, options.max_iterations);
  EXPECT_TRUE(same_radiosity(**plain, **resumed));
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace hrad
