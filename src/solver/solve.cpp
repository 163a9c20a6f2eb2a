// Solve(): builds visibility, runs the chosen algorithm, measures, and
// wraps the result as a Solution.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "solver/hrc_solver.h"
#include "solver/near_field.h"
#include "solver/radiosity_state.h"
#include "solver/shooting_solver.h"
#include "solver/solve_identity.h"
#include "solver/scratch_store.h"
#include "solver/store_checkpointer.h"
#include "solver/transfer_pages.h"
#include "storage/lmdb_page_store.h"
#include "solver/texture_solution.h"
#include "util/memory.h"
#include "visibility/visibility.h"

namespace hrad {

namespace {

class PolygonNearField final : public NearFieldOfPolygon {
 public:
  PolygonNearField(const NearField& field, uint32_t polygon) : field_(field) { field.Prepare(polygon, polygon_); }
  glm::vec3 At(glm::vec3 point) const override { return field_.At(polygon_, point); }
  glm::vec3 LeafShift(glm::vec3 centre) const override { return field_.LeafShift(polygon_, centre); }

 private:
  const NearField& field_;
  NearField::Polygon polygon_;
};

class HierarchySolution final : public Solution {
 public:
  // With `links`, a NearField over them (the clusters kept), built on
  // `pool` (the solve's: SolverOptions::threads); without, the leaves are
  // read through the elements alone.
  HierarchySolution(Hierarchy hierarchy, RadiosityState state, std::vector<Link> links = {},
                    glm::vec3 delivery_scale = glm::vec3(1.f), bool leaf_corrected = false,
                    ThreadPool* pool = nullptr)
      : hierarchy_(std::move(hierarchy)), state_(std::move(state)), links_(std::move(links)) {
    if (links_.empty()) {
      hierarchy_.ReleaseClusters();
      return;
    }
    // What only the solve's traversals read.
    state_.cluster_irradiance = {};
    state_.cluster_first = {};
    near_field_ = std::make_unique<NearField>(hierarchy_, links_, state_, delivery_scale, leaf_corrected,
                                              pool ? *pool : ThreadPool::Default());
  }

  size_t near_field_bytes() const { return near_field_ ? near_field_->bytes() : 0; }
  bool KeepsNearField() const override { return near_field_ != nullptr; }

  std::unique_ptr<NearFieldOfPolygon> NearFieldOf(uint32_t polygon) const override {
    if (!near_field_ || !near_field_->Reaches(polygon)) return nullptr;
    return std::make_unique<PolygonNearField>(*near_field_, polygon);
  }

  glm::vec3 RadiosityAt(uint32_t polygon, float u, float v) const override {
    return state_.element_radiosity[hierarchy_.LeafAt(polygon, u, v)];
  }
  glm::vec3 RadiosityAtPoint(uint32_t polygon, glm::vec3 point) const override {
    const glm::vec2 uv = hierarchy_.ParamAt(polygon, point);
    return RadiosityAt(polygon, uv.x, uv.y);
  }
  void ForEachLeaf(const std::function<void(const LeafPatch&)>& visit) const override {
    const Scene& scene = hierarchy_.scene();
    struct Visit {
      uint32_t element;
      int depth;
      uint64_t path;
    };
    std::vector<Visit> stack;
    // What the elements above the one visited gathered, by depth
    // (LeafPatch::gathered): the depth-first order sets each before its
    // subtree is visited.
    std::vector<float> above;
    const bool tell = near_field_ != nullptr;
    // What the far links gave element `e` at `depth` (the polygon's
    // clusters' with the polygon itself).
    auto far_gathered = [&](uint32_t e, int depth, uint32_t polygon) {
      return near_field_->FarGathered(e) + (depth == 0 ? near_field_->FarFromClusters(polygon) : 0.f);
    };
    LeafPatch patch;
    for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
      stack.assign(1, Visit{p, 0, 0});
      while (!stack.empty()) {
        const Visit at = stack.back();
        stack.pop_back();
        const uint32_t e = at.element;
        const ElementNode& el = hierarchy_.element(e);
        const int level = std::min(at.depth, LeafPatch::kMaxGatheredDepth);
        if (el.first_child != kNoChild) {
          if (tell && at.depth < LeafPatch::kMaxGatheredDepth) {
            above.resize(static_cast<size_t>(level));
            above.push_back(far_gathered(e, at.depth, p));
          }
          for (uint32_t k = 4; k-- > 0;) {
            const uint64_t bits = at.depth < LeafPatch::kMaxGatheredDepth ? uint64_t{k} << (2 * at.depth) : 0;
            stack.push_back(Visit{el.first_child + k, at.depth + 1, at.path | bits});
          }
          continue;
        }
        std::array<glm::vec3, 4> c;
        const int n = hierarchy_.Corners(e, c);
        patch.polygon = p;
        patch.corners.assign(c.begin(), c.begin() + n);
        Hierarchy::PlacementParams(el, n == 4, patch.params);
        patch.radiosity = state_.element_radiosity[e];
        patch.irradiance = state_.element_irradiance[e];
        patch.area = hierarchy_.Area(e);
        patch.path = at.path;
        patch.gathered.clear();
        if (tell) {
          patch.gathered.assign(above.begin(), above.begin() + level);
          patch.gathered.push_back(far_gathered(e, at.depth, p));
        }
        visit(patch);
      }
    }
  }

 private:
  Hierarchy hierarchy_;
  RadiosityState state_;
  std::vector<Link> links_;
  std::unique_ptr<NearField> near_field_;
};

// Opens the run's store, and with `resume` loads the solver's state from
// its checkpoint; without, refuses a store that holds one (a run is never
// overwritten by accident). nullptr: the run has no store.
template <class Solver>
Expected<std::unique_ptr<StoreCheckpointer>> PrepareStore(const Scene& scene, const SolverOptions& options,
                                                           const CheckpointOptions& checkpoint, Solver& solver,
                                                           SolveStats& stats) {
  if (checkpoint.store.empty()) {
    if (checkpoint.resume) return Status::InvalidInput("resuming needs a store");
    return std::unique_ptr<StoreCheckpointer>();
  }
  auto store = StoreCheckpointer::Open(checkpoint.store);
  if (!store.ok()) return store.status();
  StoreCheckpointer& c = **store;
  c.SetIdentity(SceneFingerprint(scene), OptionsFingerprint(options), checkpoint.command, checkpoint.max_time_share);
  auto header = c.Header();
  if (!header.ok()) return header.status();
  if (!checkpoint.resume) {
    if (*header)
      return Status::InvalidInput("store " + checkpoint.store + ": it holds the checkpoint of iteration " +
                                  std::to_string((*header)->iteration) +
                                  " of a run: resume it (hrad solve --resume) or give another folder");
    return store;
  }
  // Nothing committed yet (killed before its first checkpoint): the run
  // starts from the beginning, so that a farm can repeat one command line
  // until it is done.
  if (!*header) return store;
  HRAD_RETURN_IF_ERROR(c.Resume(**header, [&](ByteSource& source) { return solver.LoadState(source); }));
  solver.set_elapsed_s((*header)->elapsed_s);
  stats.resumed_from_iteration = solver.progress().iterations;
  return store;
}

// Adds a store's figures (the checkpoints' and the link branches' stores
// are counted together).
void AddStorageStats(const storage::StorageStats& s, SolveStats& stats) {
  stats.store_pages_written += s.pages_written;
  stats.store_pages_read += s.pages_read;
  stats.store_raw_bytes_written += s.raw_bytes_written;
  stats.store_stored_bytes_written += s.stored_bytes_written;
  stats.store_raw_bytes_read += s.raw_bytes_read;
  stats.store_stored_bytes_read += s.stored_bytes_read;
  stats.store_io_s += s.io_seconds;
}

void StoreStats(const StoreCheckpointer* store, SolveStats& stats) {
  if (!store) return;
  const storage::StorageStats& s = store->stats();
  stats.checkpoints = store->checkpoints();
  AddStorageStats(s, stats);
  stats.store_bytes += store->store_bytes();
}

}  // namespace

Expected<std::unique_ptr<Solution>> Solve(const Scene& scene, const SolverOptions& options, SolveStats* stats_out,
                                          const SolveCallbacks& callbacks, const CheckpointOptions& checkpoint) {
  if (!(options.epsilon > 0.0) || !std::isfinite(options.epsilon))
    return Status::InvalidInput("epsilon must be a positive number");
  // NaN compares false with everything: without these a NaN tolerance ran
  // every iteration and reported success.
  if (!(options.tolerance >= 0.0) || !std::isfinite(options.tolerance))
    return Status::InvalidInput("tolerance must be a number >= 0");
  if (!std::isfinite(options.variation_tolerance) || !(options.epsilon_floor >= 0.0) ||
      !std::isfinite(options.epsilon_floor))
    return Status::InvalidInput("variation tolerance and epsilon floor must be finite numbers (the floor >= 0)");
  if (!(options.partial_visibility_weight >= 1.0) || !std::isfinite(options.partial_visibility_weight))
    return Status::InvalidInput("the partial visibility weight must be a finite number >= 1");
  if (!std::isfinite(options.min_element_area))
    return Status::InvalidInput("the smallest element area must be a finite number");
  if (options.max_subdivision_depth > 30)
    return Status::InvalidInput("the subdivision depth must be at most 30 (4^-30 of a polygon)");
  if (options.visibility_samples < 0 || options.visibility_samples > 64)
    return Status::InvalidInput("visibility samples must be in [0, 64]");
  if (options.max_iterations < 1) return Status::InvalidInput("max iterations must be at least 1");
  if (scene.polygon_count() == 0) return Status::InvalidInput("the scene has no polygons");
  const auto start = std::chrono::steady_clock::now();
  SolveStats stats;
  stats.load_peak_rss_bytes = PeakRssBytes();

  if (options.simplify_view && options.algorithm != Algorithm::kShoot)
    return Status::InvalidInput("cluster simplification for a view needs the shooting solver");
  if (options.simplify_view && (!(options.simplify_pixels > 0.0) || options.simplify_height < 1))
    return Status::InvalidInput("cluster simplification needs a positive pixel count and image height");
  if (options.algorithm == Algorithm::kShoot && options.gather != GatherMethod::kJacobi)
    return Status::InvalidInput("the shooting solver shoots each iteration's unshot radiosity (Jacobi): no Gauss-Seidel");
  auto visibility = Visibility::Build(scene);
  if (!visibility.ok()) return visibility.status();
  stats.input_polygons = scene.polygon_count();
  stats.mem_init_bytes = scene.GeometryBytes() + scene.materials.capacity() * sizeof(Material);
  stats.mem_visibility_bytes = (*visibility)->bytes();
  stats.mem_visibility_shared_bytes = scene.polygons.capacity() * sizeof(PolygonIndices) +
                                      ((*visibility)->shares_positions() ? scene.positions.capacity() * sizeof(glm::vec3) : 0);
  std::unique_ptr<Solution> solution;
  double resumed_elapsed_s = 0.0;  // what the runs before this one spent on it
  if (options.algorithm == Algorithm::kShoot) {
    // The radiosity textures' store (before the solver, which uses it
    // until it is destroyed).
    std::unique_ptr<ScratchStore> texture_store;
    ShootingSolver solver(scene, **visibility, options);
    // The textures' share is of the pools' budget (what the fixed part leaves).
    const TexturePagingPlan plan = PlanTexturePaging(scene.polygon_count(), solver.budget_bytes());
    if (options.page_textures && plan.page) {
      // Scratch for this run only (a checkpoint holds every chunk): in the
      // temporary folder ($TMPDIR), also beside a --store, whose folder must
      // hold nothing else when it is made.
      texture_store = ScratchStore::Make("hrad-textures-");
      if (texture_store) {
        solver.PageTextures(texture_store->paged(), plan.cap_bytes, plan.mapped_bytes);
      } else {
        stats.paging_failure = "no store for the radiosity textures could be made: they stay in memory";
      }
    }
    if (options.memory_budget_bytes > 0 && solver.CommittedBytes() > options.memory_budget_bytes) {
      char text[400];
      std::snprintf(text, sizeof text,
                    "a memory budget of %llu bytes is below what this scene takes before any link: %llu bytes, "
                    "%.2f MiB (the clusters and materials, every input polygon's element and texture root, the "
                    "transfer cache, a tenth of the rest for links used on the fly)",
                    static_cast<unsigned long long>(options.memory_budget_bytes),
                    static_cast<unsigned long long>(solver.CommittedBytes()),
                    static_cast<double>(solver.CommittedBytes()) / 1048576.0);
      return Status::InvalidInput(text);
    }
    auto store = PrepareStore(scene, options, checkpoint, solver, stats);
    if (!store.ok()) return store.status();
    resumed_elapsed_s = solver.progress().elapsed_s;
    // The link branches' log goes in a folder beside the run's store (never
    // in the checkpoints' way), or in a temporary one.
    std::unique_ptr<ScratchStore> branches;
    std::unique_ptr<TransferPages> pages;
    if (options.page_branches && options.memory_budget_bytes > 0 && solver.paging_reserve_bytes() > 0) {
      branches = *store ? ScratchStore::InRun(checkpoint.store, "branches") : ScratchStore::Make("hrad-pages-");
      if (branches) {
        // Each of its two files may take a quarter of the disk's free space:
        // a huge hall's log must not fill the disk (a full file only ends
        // that shot's log).
        std::error_code ec;
        const std::filesystem::space_info space = std::filesystem::space(branches->folder(), ec);
        const uint64_t max_file_bytes = ec ? 0 : std::max<uint64_t>(space.available / 4, 1);
        pages = std::make_unique<TransferPages>(branches->folder(), solver.paging_reserve_bytes(), max_file_bytes);
      } else {
        stats.paging_failure = "no store for link branches could be made: the solve runs in core";
      }
    }
    solver.set_pages(pages.get());
    Status run = solver.Run(stats, callbacks, store->get());
    StoreStats(store->get(), stats);
    if (texture_store) {
      AddStorageStats(texture_store->paged().stats(), stats);
      stats.store_bytes += texture_store->bytes();
    }
    if (pages) {
      AddStorageStats(pages->storage_stats(), stats);
      stats.store_bytes += pages->file_bytes();
      stats.paged_branch_lookups = pages->stats().lookups;
      stats.paged_branch_hits = pages->stats().hits;
      stats.paged_transfers_read = pages->stats().transfers_read;
      stats.paged_branches_written = pages->stats().pages_written;
      stats.paged_full_shots = pages->stats().full_shots;
      stats.paged_log_peak_bytes = pages->stats().peak_bytes;
      stats.paged_log_reserve_bytes = solver.paging_reserve_bytes();
      if (!pages->failure().empty()) stats.paging_failure = pages->failure();
    }
    if (!run.ok()) return run;
    // Memory, counted where it is allocated (pools know their sizes).
    stats.mem_clusters_bytes = solver.hierarchy().cluster_bytes() + solver.cluster_state_bytes();
    stats.mem_hierarchy_bytes = solver.hierarchy_bytes();
    // The polygons' texture roots as far as they are resident: all of them
    // in core, the cap's share when paged.
    stats.mem_polygons_bytes =
        solver.hierarchy().polygon_element_bytes() +
        std::min<uint64_t>(scene.polygon_count() * RadiosityTextures::kBytesPerNode, solver.TextureBudgetBytes());
    stats.mem_textures_bytes = solver.texture_bytes();
    stats.mem_links_bytes = solver.links_bytes();
    std::vector<SimplifiedCluster> simplified;
    std::vector<uint32_t> polygon_cluster;
    solver.SimplifiedOutput(simplified, polygon_cluster);
    // The links freed; paged textures stay paged for the output.
    const bool paged = texture_store && solver.texture_pager() && solver.texture_pager()->enabled();
    TexturePaging paging;
    if (paged) paging = {std::move(texture_store), solver.texture_cap_bytes(), plan.mapped_bytes};
    HRAD_RETURN_IF_ERROR(
        solver.FinishSolve(paged ? ShootingSolver::Textures::kKeepPaged : ShootingSolver::Textures::kLoad));
    solution = MakeTextureSolution(solver.TakeHierarchy(), solver.TakeTextures(), std::move(simplified),
                                   std::move(polygon_cluster), std::move(paging));
  } else {
    HrcSolver solver(scene, **visibility, options);
    auto store = PrepareStore(scene, options, checkpoint, solver, stats);
    if (!store.ok()) return store.status();
    resumed_elapsed_s = solver.progress().elapsed_s;
    Status run = solver.Run(stats, callbacks, store->get());
    StoreStats(store->get(), stats);
    if (!run.ok()) return run;
    stats.mem_clusters_bytes = solver.hierarchy().cluster_bytes() + solver.state().cluster_bytes();
    stats.mem_hierarchy_bytes =
        solver.hierarchy().element_bytes() + solver.state().element_bytes() + solver.level_sums_bytes();
    stats.mem_polygons_bytes =
        solver.hierarchy().polygon_element_bytes() + scene.polygon_count() * RadiosityState::kBytesPerElement;
    stats.mem_links_bytes = solver.links_bytes();
    const glm::vec3 delivery = solver.delivery_scale();
    const auto near_start = std::chrono::steady_clock::now();
    auto* hierarchy_solution =
        options.near_field
            ? new HierarchySolution(solver.TakeHierarchy(), solver.TakeState(), solver.TakeLinks(), delivery,
                                    options.leaf_correction, &solver.pool())
            : new HierarchySolution(solver.TakeHierarchy(), solver.TakeState());
    solution.reset(hierarchy_solution);
    stats.mem_near_field_bytes = hierarchy_solution->near_field_bytes();
    if (options.near_field)
      stats.near_field_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - near_start).count();
  }
  try {  // a paged solution reads its chunks back (TextureSolution)
    const EnergyFigures energy = MeasureEnergy(scene, *solution);
    stats.energy_gain = energy.bound_excess;
    stats.absorbed_fraction = energy.absorbed_fraction;
  } catch (const TextureBackingError& e) {
    return Status::IoError(e.what());
  }
  stats.mem_total_bytes = stats.mem_init_bytes + stats.mem_clusters_bytes + stats.mem_hierarchy_bytes +
                          stats.mem_links_bytes + stats.mem_visibility_bytes;
  // A resumed solve's time includes what the runs before it spent.
  stats.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.time_s += resumed_elapsed_s;
  stats.peak_rss_bytes = PeakRssBytes();
  if (stats_out) *stats_out = stats;
  return solution;
}

}  // namespace hrad
