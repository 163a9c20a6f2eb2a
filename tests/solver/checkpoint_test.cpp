// Checkpoints of both solvers: a solve interrupted after any iteration and
// resumed from its saved state ends bit for bit where an uninterrupted one
// does; thread counts do not change a result (so a checkpoint need not
// record them); damaged state is refused; Solve() with a store refuses
// another scene's or options' checkpoint.
#include <unistd.h>
#include <cstring>
#include <filesystem>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "hrad/solver.h"
#include "scene/procedural.h"
#include "solver/hrc_solver.h"
#include "solver/shooting_solver.h"
#include "solver/solve_identity.h"
#include "solution_bits.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

// Keeps the state of every iteration in memory; "kills" the run (returns
// an error) after iteration `stop_after`.
class RecordingCheckpointer final : public Checkpointer {
 public:
  explicit RecordingCheckpointer(int stop_after) : stop_after_(stop_after) {}
  Status AfterIteration(const RunProgress& progress, uint64_t, const std::function<Status(ByteSink&)>& write) override {
    MemoryBytes bytes;
    HRAD_RETURN_IF_ERROR(write(bytes));
    states_.push_back(bytes.bytes());
    if (progress.iterations == stop_after_) return Status::IoError("killed");
    return Status::Ok();
  }
  uint64_t store_bytes() const override { return 0; }
  void ReportIo(IterationReport&) const override {}
  const std::vector<std::vector<uint8_t>>& states() const { return states_; }

 private:
  int stop_after_;
  std::vector<std::vector<uint8_t>> states_;
};

// Every leaf's radiosity, bit for bit, in the solution's order.
template <class Solver>
std::vector<float> Radiosity(Solver& solver);

template <>
std::vector<float> Radiosity(ShootingSolver& solver) {
  return RadiosityBits(solver);
}

template <>
std::vector<float> Radiosity(HrcSolver& solver) {
  std::vector<float> out;
  for (const glm::vec3& b : solver.state().element_radiosity) out.insert(out.end(), {b.x, b.y, b.z});
  return out;
}

// Solves uninterrupted, then interrupted after each of a few iterations and
// resumed in a fresh solver from the saved state: same bits, same rays,
// same links, same state at the end.
template <class Solver>
void ExpectResumeIsExact(const Scene& scene, const SolverOptions& options) {
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  Solver whole(scene, **visibility, options);
  SolveStats whole_stats;
  RecordingCheckpointer record(-1);
  ASSERT_TRUE(whole.Run(whole_stats, {}, &record).ok());
  ASSERT_GE(whole_stats.iterations, 3) << "too short a solve to interrupt";
  const std::vector<float> expected = Radiosity(whole);
  MemoryBytes final_state;
  ASSERT_TRUE(whole.SaveState(final_state).ok());
  for (int stop : {1, 2, whole_stats.iterations - 1}) {
    Solver first(scene, **visibility, options);
    SolveStats s1;
    RecordingCheckpointer killer(stop);
    ASSERT_FALSE(first.Run(s1, {}, &killer).ok());
    ASSERT_EQ(killer.states().size(), static_cast<size_t>(stop));
    // What the interrupted run saved is what the whole run saved then.
    ASSERT_EQ(killer.states().back(), record.states()[static_cast<size_t>(stop - 1)]) << "iteration " << stop;
    Solver resumed(scene, **visibility, options);
    MemoryBytes saved(killer.states().back());
    ASSERT_TRUE(resumed.LoadState(saved).ok());
    EXPECT_EQ(resumed.progress().iterations, stop);
    SolveStats s2;
    ASSERT_TRUE(resumed.Run(s2, {}).ok());
    EXPECT_EQ(s2.iterations, whole_stats.iterations) << "resumed after " << stop;
    EXPECT_EQ(s2.rays, whole_stats.rays) << "resumed after " << stop;
    EXPECT_EQ(s2.links, whole_stats.links) << "resumed after " << stop;
    EXPECT_TRUE(SameBits(Radiosity(resumed), expected)) << "resumed after " << stop;
    MemoryBytes end_state;
    ASSERT_TRUE(resumed.SaveState(end_state).ok());
    EXPECT_EQ(end_state.bytes(), final_state.bytes()) << "resumed after " << stop;
  }
}

SolverOptions Shoot(uint64_t budget) {
  SolverOptions o;
  o.algorithm = Algorithm::kShoot;
  o.memory_budget_bytes = budget;
  return o;
}

TEST(CheckpointTest, ShootingResumesExactly) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  ExpectResumeIsExact<ShootingSolver>(scene, Shoot(0));
}

// Under a budget the cut-off and the cache decide from capacities: the
// state must carry them.
TEST(CheckpointTest, ShootingUnderABudgetResumesExactly) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  ExpectResumeIsExact<ShootingSolver>(scene, Shoot(250'000));
}

TEST(CheckpointTest, StandardResumesExactly) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions o;
  ExpectResumeIsExact<HrcSolver>(scene, o);
  o.gather = GatherMethod::kGaussSeidel;
  o.leaf_correction = true;
  o.epsilon = 1e-3;
  ExpectResumeIsExact<HrcSolver>(scene, o);
  SolverOptions levelled;
  levelled.level_sums = true;  // its coverage and factors are in the checkpoint
  ExpectResumeIsExact<HrcSolver>(scene, levelled);
}

// The fingerprint leaves the thread count out: both solvers must give the
// same bits on one thread and on several.
TEST(CheckpointTest, ThreadCountDoesNotChangeTheResult) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  for (SolverOptions o : {Shoot(0), Shoot(250'000), SolverOptions{}}) {
    std::vector<std::vector<float>> results;
    for (unsigned threads : {1u, 2u, 3u}) {
      o.threads = threads;
      SolveStats s;
      if (o.algorithm == Algorithm::kShoot) {
        ShootingSolver solver(scene, **visibility, o);
        ASSERT_TRUE(solver.Run(s, {}).ok());
        results.push_back(Radiosity(solver));
      } else {
        HrcSolver solver(scene, **visibility, o);
        ASSERT_TRUE(solver.Run(s, {}).ok());
        results.push_back(Radiosity(solver));
      }
    }
    EXPECT_TRUE(SameBits(results[0], results[1]));
    EXPECT_TRUE(SameBits(results[0], results[2]));
  }
  SolverOptions a = Shoot(0), b = Shoot(0);
  b.threads = 7;
  EXPECT_EQ(OptionsFingerprint(a), OptionsFingerprint(b));
  b.epsilon = 3e-4;
  EXPECT_NE(OptionsFingerprint(a), OptionsFingerprint(b));
  b = a;
  b.local_epsilon = false;
  EXPECT_NE(OptionsFingerprint(a), OptionsFingerprint(b));
}

// A damaged stream is refused as Corrupt, wherever it is cut or changed.
TEST(CheckpointTest, DamagedStateIsRefused) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  RecordingCheckpointer killer(2);
  {
    ShootingSolver solver(scene, **visibility, Shoot(0));
    SolveStats s;
    ASSERT_FALSE(solver.Run(s, {}, &killer).ok());
  }
  const std::vector<uint8_t>& state = killer.states().back();
  for (size_t cut : {size_t{0}, size_t{5}, state.size() / 3, state.size() / 2, state.size() - 1}) {
    ShootingSolver solver(scene, **visibility, Shoot(0));
    MemoryBytes truncated(std::vector<uint8_t>(state.begin(), state.begin() + static_cast<std::ptrdiff_t>(cut)));
    Status st = solver.LoadState(truncated);
    EXPECT_EQ(st.code(), StatusCode::kCorrupt) << "cut at " << cut << ": " << st.message();
  }
  {  // Trailing bytes.
    std::vector<uint8_t> longer = state;
    longer.push_back(0);
    ShootingSolver solver(scene, **visibility, Shoot(0));
    MemoryBytes source(longer);
    EXPECT_EQ(solver.LoadState(source).code(), StatusCode::kCorrupt);
  }
  {  // The standard solver's state read by the shooting solver.
    RecordingCheckpointer other(1);
    HrcSolver hrc(scene, **visibility, SolverOptions{});
    SolveStats s;
    ASSERT_FALSE(hrc.Run(s, {}, &other).ok());
    ShootingSolver solver(scene, **visibility, Shoot(0));
    MemoryBytes source(other.states().back());
    EXPECT_EQ(solver.LoadState(source).code(), StatusCode::kCorrupt);
  }
  {  // A hostile vector size (the first vector's size field set huge).
    std::vector<uint8_t> hostile = state;
    // magic (4) + layout (8) + progress tag and fields, then the hierarchy's
    // tag (4) and its first vector's size: find the tag instead of counting.
    const uint32_t tag = 0x48494552u;
    auto at = std::search(hostile.begin(), hostile.end(), reinterpret_cast<const uint8_t*>(&tag),
                          reinterpret_cast<const uint8_t*>(&tag) + 4);
    ASSERT_NE(at, hostile.end());
    const uint64_t huge = uint64_t{1} << 60;
    std::memcpy(&*(at + 4), &huge, 8);
    ShootingSolver solver(scene, **visibility, Shoot(0));
    MemoryBytes source(hostile);
    EXPECT_EQ(solver.LoadState(source).code(), StatusCode::kCorrupt);
  }
}

// Solve() with a store: a fresh run commits; the same folder is refused to
// a fresh run; resuming a finished run gives its result; another scene or
// other options are refused.
TEST(CheckpointTest, SolveWithAStoreRefusesForeignCheckpoints) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("hrad_checkpoint_test_store_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions o = Shoot(0);
  CheckpointOptions c;
  c.store = dir.string();
  c.command = "test";
  c.max_time_share = 0.0;
  SolveStats fresh;
  auto a = Solve(scene, o, &fresh, {}, c);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(fresh.checkpoints, static_cast<uint64_t>(fresh.iterations));
  EXPECT_GT(fresh.store_pages_written, 0u);
  EXPECT_GT(fresh.store_raw_bytes_written, fresh.store_stored_bytes_written);  // compressed
  EXPECT_GT(fresh.store_bytes, 0u);

  SolveStats again;
  auto refused = Solve(scene, o, &again, {}, c);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(refused.status().message().find("resume"), std::string::npos) << refused.status().message();

  c.resume = true;
  SolveStats resumed;
  auto b = Solve(scene, o, &resumed, {}, c);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(resumed.resumed_from_iteration, fresh.iterations);
  EXPECT_EQ(resumed.iterations, fresh.iterations);
  EXPECT_EQ(resumed.rays, fresh.rays);
  EXPECT_GT(resumed.store_pages_read, 0u);
  for (uint32_t p = 0; p < scene.polygon_count(); p += 7) {
    const glm::vec3 x = (*a)->RadiosityAt(p, 0.3f, 0.6f), y = (*b)->RadiosityAt(p, 0.3f, 0.6f);
    EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0) << "polygon " << p;
  }

  SolverOptions other = o;
  other.epsilon = 3e-4;
  auto wrong_options = Solve(scene, other, nullptr, {}, c);
  ASSERT_FALSE(wrong_options.ok());
  EXPECT_NE(wrong_options.status().message().find("other solver options"), std::string::npos);
  Scene furnace = MakeFurnace(0.5f);
  ASSERT_TRUE(ValidateScene(furnace, "furnace").ok());
  auto wrong_scene = Solve(furnace, o, nullptr, {}, c);
  ASSERT_FALSE(wrong_scene.ok());
  EXPECT_NE(wrong_scene.status().message().find("another scene"), std::string::npos);
  SolverOptions standard;
  auto wrong_solver = Solve(scene, standard, nullptr, {}, c);
  EXPECT_FALSE(wrong_solver.ok());

  auto info = ReadStoreCheckpoint(dir.string());
  ASSERT_TRUE(info.ok()) << info.status().message();
  ASSERT_TRUE(info->has_value());
  EXPECT_EQ((*info)->iteration, fresh.iterations);
  EXPECT_EQ((*info)->command, "test");
  std::filesystem::remove_all(dir);
  auto none = ReadStoreCheckpoint(dir.string());
  EXPECT_FALSE(none.ok());
}

}  // namespace
}  // namespace hrad
