// Solving a scene: options, statistics, and access to the result.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "hrad/scene.h"
#include "hrad/status.h"

namespace hrad {

enum class Algorithm {
  kHrc,    // standard BFA hierarchical radiosity with clustering, gathering, all links stored
  kShoot,  // memory-controlled shooting with a link hierarchy and radiosity textures (doc/shooting.md)
};

enum class GatherMethod { kJacobi, kGaussSeidel };

struct SolverOptions {
  Algorithm algorithm = Algorithm::kHrc;
  // BFA refinement: a link is refined while rho_R * B_E * F * A_R exceeds
  // epsilon times the scene's emitted power (largest channel), scaled by
  // local_epsilon below. 2e-4 with local_epsilon refines a lone room
  // (Cornell box, a furnished room) as 1e-4 did without it, at the same
  // cost (doc/solver.md, "Refinement at any scale").
  double epsilon = 2e-4;
  // Scale-invariant refinement: the scene's emitted power above is scaled,
  // link by link, by the share of the scene's radiosity power (area x B)
  // that leaves the smallest cluster holding both ends, so that a room is
  // refined as it would be alone, however large the hall around it (doc/
  // solver.md, "Refinement at any scale"). false: one threshold for the
  // whole scene, as the paper.
  bool local_epsilon = true;
  // Receiver-relative refinement, beside BFA: a link is also refined while
  // the error of pushing its coefficient to the receiver's descendants,
  // rho_R * B_E * (spread of F over R), exceeds variation_tolerance times the
  // receiver's radiosity (at least this link's share of it), unless that
  // error carries less than epsilon_floor * epsilon of power. It catches the
  // contact edges and dim rooms that a power threshold leaves coarse; <= 0
  // turns it off (pure BFA).
  double variation_tolerance = 0.0;
  double epsilon_floor = 0.01;
  // Standard solver: the BFA power of a link split from one whose occlusion
  // rays were partly blocked (0 < visibility < 1; Link::near_shadow) counts
  // this many times over. Its error is not the kernel's smooth spread over
  // the receiver, which epsilon measures, but a shadow's edge across it: the
  // light that one part of the receiver takes and another does not. Where
  // it is trusted as a mean, a floor under a shelf took the room's light
  // (MH: RMS 0.292 at 1, 0.246 at 8, in 1.15x the wall time). The parent's
  // verdict, not the link's own rays': deciding on those biases what is
  // kept. 1: plain BFA (doc/solver.md, "Partly blocked links").
  double partial_visibility_weight = 8.0;
  // The smallest element (doc/solver.md, "The smallest element"): no
  // element split for a link below 1e-4 x the squared diagonal of the
  // smallest cluster holding both its ends, nor below its polygon's area x
  // 4^-max_subdivision_depth (<= 0: no depth limit), nor below
  // min_element_area m^2 (<= 0: the visibility offset squared, what an
  // occlusion ray resolves). None follows the scene's bounds: a room is
  // subdivided alike alone and in a hall.
  double min_element_area = 0.0;
  int max_subdivision_depth = 8;
  int visibility_samples = 4;  // occlusion segments per link (0: no occlusion)
  // Leaf kernel correction (off: plain HRC): irradiance that a leaf
  // inherits from links held by its ancestor elements is scaled by (sum over
  // those links of the leaf's own coefficient to the emitter) / (sum of the
  // ancestors' coefficients), the leaf's coefficients by the same kernels
  // and with the links' visibility. Plain HRC gives a leaf near a shared
  // edge its parent's average view of the adjacent wall; the form-factor
  // sums spread by several percent and bright leaves with large sums
  // re-emit more than they should, a gain growing as rho / (1 - rho)
  // (furnace R = 0.9: 3.9% high at epsilon 1e-4; with it, 0.003%). Costs
  // 3-5x the solve time of the Cornell box (see doc/solver.md).
  bool leaf_correction = false;
  // Standard solver only: within each input polygon, the coefficient sums
  // of its closed leaves (those whose hemisphere sees only polygon fronts,
  // by 16 rays each) are levelled to the polygon's mean, by a symmetric
  // factor per leaf that scales what it gathers and what it emits alike
  // (reciprocity kept). It removes the spread that pushing a parent's
  // average coefficients down to its leaves gives them, whose energy gain
  // grows as rho / (1 - rho), without moving any polygon's coupling to the
  // rest of the scene. Closed furnace at rho 0.9 and 0.99: exact to 0.1%
  // (plain: +5.6%, +17.5%) at the plain solve's time; but bright closed
  // rooms come out darker than plain (doc/solver.md, "Levelled sums").
  bool level_sums = false;
  // Both solvers: no iteration delivers more light to the surfaces than its
  // links carried from their emitters (DeliveryScale, ShotDelivery in
  // solver/solver_common.h; doc/solver.md, "No iteration delivers more than
  // it sends"). Scales nothing in an open scene; in closed bright ones it
  // removes the transfers' gain (furnace at rho 0.9: +5.7% / +6.8% off,
  // -0.1% on; at 0.99 the shooting solver diverges off). Off: what the
  // transfers estimate is delivered as it is.
  bool conserve_delivery = true;
  // Standard solver only: the solution keeps its links and clusters for
  // the output, which gathers the light of near surfaces again at each of
  // the lit scene's vertices (Solution::NearFieldOf, solver/near_field.h):
  // creases and contact lines drawn rather than averaged over the leaves.
  // Changes no leaf; off: the solution frees them at once (hrad solve
  // turns it off when it writes neither a lit scene nor an image).
  bool near_field = true;
  // Standard solver only: where all the rays of a link between two surface
  // elements found it unblocked and it is split, a walk of the clusters
  // tries to prove that no polygon enters the hull of the two elements
  // (transport/clear_shaft.h); the links below it then take visibility 1
  // without casting rays, the value the rays would give. Off: every link's
  // rays are cast (the same radiosity, more rays).
  bool clear_shafts = true;
  GatherMethod gather = GatherMethod::kJacobi;
  // Shooting only: the budget (bytes) for links, elements and radiosity
  // textures; 0: none. Links are stored down to a cut-off depth of the link
  // hierarchy estimated from it (used on the fly below), no link is stored
  // and no element made while the resident bytes exceed it.
  uint64_t memory_budget_bytes = 0;
  // Shooting under a budget: link branches out of core. The links below
  // the cut-off are made again every shot; the transfers a shot evaluates
  // are logged to a file in the traversal's order (beside the run's
  // --store, or in a temporary folder) and the next shot reads them back
  // instead of evaluating them again (solver/transfer_pages.h). The log
  // takes 1/32 of the pools' budget; the radiosity is the same with or
  // without its files. SH at 6 MiB: 31.6 -> 22.5 s, 60.8 M -> 18.8 M
  // rays; MH at 16 MiB: 74.6 -> 59.4 s, 130 M -> 46.8 M rays, the same
  // peak RSS (doc/storage.md, "Link branches").
  bool page_branches = true;
  // Shooting under a budget: the radiosity textures out of core
  // (doc/storage.md, "Radiosity textures"). They are kept in chunks of
  // 1,024 polygons; the roots' unshot radiosity (24 bytes a polygon, read
  // wherever an emitter's receivers are) stays in memory, and of the rest
  // (20 bytes a polygon and every subdivision node's 44) only the chunks
  // that fit in the textures' quarter of the budget (at least 8 chunks'
  // roots, with the store's pages that stay mapped): the others wait in a
  // page store (a temporary one, in $TMPDIR) until the traversal needs
  // them again. The budget then counts that quarter instead of every
  // texture, so it holds more links, and a budget too small for every
  // texture root can still be solved. Used where it counts less than all
  // of them in memory and the scene has more than 8 chunks
  // (PlanTexturePaging, solver/texture_pager.h). Paging itself never changes the radiosity (chunks
  // are copied bit for bit); counting the textures so does (off: all of
  // them in memory and in the budget).
  bool page_textures = true;
  // Shooting only: a fresh link that will be refined casts no occlusion
  // rays (its coefficient comes from its children); one refined and then
  // gathered, or found in the cache or the log, casts them when it needs
  // them, seeded as before. The radiosity is the same bit for bit (off: for
  // the test that says so); CH under 64 MiB, two shots: 42% fewer rays
  // (doc/shooting.md, "Rays only where a link is gathered").
  bool defer_visibility = true;
  // Shooting only: replace a polygon's subdivision by its radiosity texture
  // once no link refers to it (off: the subdivision stays, for tests).
  bool texture_replacement = true;
  // Shooting only: cluster simplification (the paper's section 5.3) for the
  // view of `simplify_view`, rendered simplify_height pixels high (square
  // pixels). After the second iteration (the direct light and its first
  // bounce shot at full resolution, every cluster's self-link refined once)
  // each largest cluster whose bounding sphere projects to fewer than
  // `simplify_pixels` pixels, and that holds no emitter, loses its
  // children (and the links below it): from then on it is a volumetric
  // point element of Sillion's isotropic model, with one radiosity, unshot
  // radiosity and irradiance, its mean reflectance and the self form factor
  // its contents had; its polygons show its radiosity. The size is judged
  // from the distance alone, inside the frustum or not: a room behind the
  // camera is not lost for being out of sight (its light reaches the view).
  std::optional<Camera> simplify_view;
  int simplify_height = 512;
  double simplify_pixels = 16.0;
  // Stop when the estimated power of the change still to come (the last
  // iteration's, continued as a geometric series of the measured ratio of
  // successive changes) is below tolerance x the power of the radiosity:
  // the mean radiosity is then within about `tolerance` of the converged
  // one on the same mesh (the standard solver also waits for its
  // refinement to settle)...
  double tolerance = 1e-3;
  int max_iterations = 2000;  // ... or after this many iterations
  uint64_t seed = 1;
  unsigned threads = 0;  // 0: one per hardware thread
};

// Measured figures of a solve, named after the paper's Table 1.
struct SolveStats {
  uint64_t input_polygons = 0;
  uint64_t mem_init_bytes = 0;       // input scene geometry and materials
  uint64_t mem_clusters_bytes = 0;   // cluster pools (nodes, child lists, samples, radiosity)
  uint64_t links = 0;
  uint64_t elements = 0;             // surface elements incl. input polygons and subdivision
  uint64_t mem_hierarchy_bytes = 0;  // element pools and their radiosity state
  // The part of mem_hierarchy_bytes that is one record per input polygon
  // whatever the solve does (its element, and its radiosity state or texture
  // root): the paper's memhier leaves it out ("excluding initial
  // polygons"), and so do bench/table2.py's paper-style gains.
  uint64_t mem_polygons_bytes = 0;
  uint64_t mem_links_bytes = 0;
  uint64_t mem_visibility_bytes = 0; // Embree BVH and buffers
  // The scene's positions and indices that Embree reads in place (shared
  // buffers, in mem_init_bytes): with mem_visibility_bytes, the visibility
  // structure, the one part of a shooting solve that --memory does not cap.
  uint64_t mem_visibility_shared_bytes = 0;
  uint64_t mem_total_bytes = 0;      // all of the above
  // The near field the solution keeps for the output (SolverOptions::
  // near_field: its fits and link indexes; the links and clusters it reads
  // are those above), built after the solve: not in mem_total_bytes.
  uint64_t mem_near_field_bytes = 0;
  double near_field_s = 0.0;  // its build, in time_s
  // Largest transient memory of a refinement pass (its work lists, the links
  // being built and the previous ones): not resident between passes, so not
  // in mem_total_bytes, but part of the peak RSS.
  uint64_t mem_refine_peak_bytes = 0;
  uint64_t peak_rss_bytes = 0;       // getrusage at the end
  // The process's peak RSS when Solve() began: for hrad solve, the load's
  // own peak (the scene read, before any solver structure).
  uint64_t load_peak_rss_bytes = 0;
  // Shooting: radiosity texture nodes and their bytes (in mem_hierarchy_bytes),
  // the budget, the largest resident links + elements + textures seen
  // during the solve, and the shallowest cut-off depth of stored links that
  // an iteration used (-1: none).
  uint64_t texture_nodes = 0;
  uint64_t mem_textures_bytes = 0;
  uint64_t mem_budget_bytes = 0;
  uint64_t mem_resident_peak_bytes = 0;
  int cutoff_depth = -1;
  // Shooting with a view: clusters simplified to volumetric point elements,
  // and the input polygons they held.
  uint64_t simplified_clusters = 0;
  uint64_t simplified_polygons = 0;
  int iterations = 0;
  uint64_t rays = 0;
  double epsilon = 0.0;
  double time_s = 0.0;
  double residual = 0.0;             // last estimated remaining relative change
  bool converged = false;
  // Stopped because the change had grown for several iterations in a row
  // (transfers that gain energy: a closed scene of reflectance near 1);
  // the result is not converged and too bright.
  bool diverged = false;
  // How far the solution's power exceeds what any scene can hold (the sum
  // of area x B over (emitted power) / (1 - largest reflectance), per
  // channel, minus 1; 0 where it does not): a proven energy gain, from
  // form-factor sums above 1 in closed bright scenes. hrad solve warns
  // above 2%.
  double energy_gain = 0.0;
  // The power the surfaces absorb over the power they emit (channels
  // summed): 1 in a closed scene but for light on polygons' backs, below 1
  // by what escapes an open one. A closed scene below 1 lost light in its
  // transfers (the halls at the defaults, standard solver: SH 0.989, MH
  // 0.978; shooting, in core: SH 0.962, MH 0.938; doc/solver.md).
  double absorbed_fraction = 0.0;
  // The least scale an iteration put on the light its links delivered, so
  // as to deliver no more than they sent (DeliveryScale in
  // solver/solver_common.h; doc/solver.md): 1 where the transfers never
  // delivered more than they sent (open scenes), below 1 in closed bright
  // ones whose transfers gain energy.
  double least_delivery_scale = 1.0;
  // With a store (CheckpointOptions): the checkpoints committed, the
  // iteration a resumed solve started from (0: a fresh one), the pages and
  // bytes (raw: before compression; stored: in the store) written and
  // read, the time spent in the store and its codec, and the store's size
  // at the end.
  uint64_t checkpoints = 0;
  int resumed_from_iteration = 0;
  uint64_t store_pages_written = 0, store_pages_read = 0;
  uint64_t store_raw_bytes_written = 0, store_stored_bytes_written = 0;
  uint64_t store_raw_bytes_read = 0, store_stored_bytes_read = 0;
  double store_io_s = 0.0;
  uint64_t store_bytes = 0;
  // Link branches out of core (SolverOptions::page_branches): transfers
  // asked for and found in the log (each an evaluation saved), transfers
  // read back from it, its pages written, and the failure that stopped
  // paging ("": none).
  uint64_t paged_branch_lookups = 0, paged_branch_hits = 0;
  uint64_t paged_transfers_read = 0, paged_branches_written = 0;
  // Shots whose log reached its files' limit (a quarter of the disk's free
  // space each), the most the log held in memory and its share of the
  // budget (TransferPages::ReservedBytes), which holds it.
  uint64_t paged_full_shots = 0, paged_log_peak_bytes = 0, paged_log_reserve_bytes = 0;
  // Radiosity textures out of core (SolverOptions::page_textures): whether
  // they were paged, the most of them in memory (bytes), and the chunks
  // read back from and written to the store, and the emitters' values
  // found in the shot cache instead of their chunks (doc/storage.md).
  bool paged_textures = false;
  uint64_t texture_resident_peak_bytes = 0;
  uint64_t texture_chunks_read = 0, texture_chunks_written = 0;
  uint64_t texture_shot_cache_hits = 0;
  std::string paging_failure;
};

// Checkpoints of a solve in a page store (an LMDB folder, doc/storage.md):
// after an iteration the whole solver state is committed in one
// transaction, so that a run killed at any moment resumes from its last
// commit and ends with the radiosity an uninterrupted run gives, bit for
// bit.
struct CheckpointOptions {
  std::string store;    // the store's folder (made if missing); "": no checkpoints
  // Continue from the store's checkpoint (refused if it is another scene's
  // or options'); a store with none yet starts the run from the beginning.
  bool resume = false;
  std::string command;  // recorded with each checkpoint: what resumes the run (hrad solve records its command line)
  // The most of the solve's time that checkpoints may take: after an
  // iteration the state is committed once the time since the last commit
  // is at least (1 - share) / share times what that commit took; 0: after
  // every iteration. The last iteration is always committed.
  double max_time_share = 0.1;
};

// What a store holds: its checkpoint's iteration, whether the run had
// finished, and the command recorded with it.
struct StoreCheckpointInfo {
  int64_t iteration = 0;
  std::string command;
};
// nullopt: the folder is an hrad store with no checkpoint. Errors: not a
// store, another format version, a damaged header.
Expected<std::optional<StoreCheckpointInfo>> ReadStoreCheckpoint(const std::string& store);

// Progress of one iteration, for progress bars.
struct IterationReport {
  int iteration = 0;
  uint64_t links = 0;
  uint64_t links_refined = 0;
  uint64_t rays = 0;            // occlusion rays so far
  uint64_t resident_bytes = 0;  // shooting: allocated links, elements and textures now
  uint64_t store_bytes = 0;     // with a store: its size after the last checkpoint
  // With a store, so far: pages written and read, bytes written raw and
  // as stored (compressed), and the time in the store and its codec; the
  // checkpoints' store and the radiosity textures' together, as in SolveStats.
  uint64_t store_pages_written = 0, store_pages_read = 0;
  uint64_t store_raw_bytes_written = 0, store_stored_bytes_written = 0;
  double store_io_s = 0.0;
  double residual = 0.0;
  double elapsed_s = 0.0;
};

class Solution;

struct SolveCallbacks {
  std::function<void(const IterationReport&)> on_iteration;
};

// Solves `scene` (which must have passed ValidateScene and outlive the
// Solution). Errors: Embree failure (kInternal), bad options (kInvalidInput);
// with a store: its errors (kIoError, kNoSpace: the store keeps its last
// checkpoint), and a store that cannot be resumed (kInvalidInput: another
// scene's or options', none; kCorrupt; kUnsupported: another format).
Expected<std::unique_ptr<Solution>> Solve(const Scene& scene, const SolverOptions& options, SolveStats* stats = nullptr,
                                          const SolveCallbacks& callbacks = {},
                                          const CheckpointOptions& checkpoint = {});

// One leaf element of the solution: where it lies and its radiosity.
struct LeafPatch {
  uint32_t polygon;
  std::vector<glm::vec3> corners;  // 3 or 4, world space, the polygon's winding
  std::vector<glm::vec2> params;   // the corners in the polygon's parameter domain
  glm::vec3 radiosity;             // W/m^2, linear RGB
  glm::vec3 irradiance;            // W/m^2 arriving (radiosity = emission + reflectance * irradiance)
  float area;
  // Where the leaf's far light was gathered, for the lit scene's far
  // shadows (output/lit_scene_writer.cpp): the element at each depth of
  // its polygon's tree is the one whose index bits (`path`, 2 bits a
  // level, the root's child first from the lowest) match, and `gathered[k]`
  // is the channel sum of what the far links (those not in the near field)
  // gave the element at depth k of what their emitters reflect (k = 0: the
  // polygon's root and the clusters that hold it; the last: the leaf's own
  // links). Empty where the solution does not tell. Levels below
  // kMaxGatheredDepth, which no default solve reaches, are left out but for
  // the leaf's own.
  static constexpr int kMaxGatheredDepth = 28;
  std::vector<float> gathered;
  uint64_t path = 0;
};

// A cluster the solver simplified (SolverOptions::simplify_view): its
// bounding box and radiosity, the paper's display of it.
struct SimplifiedCluster {
  glm::vec3 lo, hi;
  glm::vec3 radiosity;    // W/m^2, linear RGB
  glm::vec3 reflectance;  // area-weighted mean of its polygons'
};

// What Solution::NearFieldOf gives for one polygon, in W/m^2 of irradiance.
class NearFieldOfPolygon {
 public:
  virtual ~NearFieldOfPolygon() = default;
  // What near surfaces reflect to the world point `point` of the polygon
  // (their emission left out: the output's direct light gathers it).
  virtual glm::vec3 At(glm::vec3 point) const = 0;
  // What the leaf at `centre` (a world point inside it) lacks of its own
  // mean irradiance from near surfaces, emission included, where the solve
  // gave it its ancestors' mean.
  virtual glm::vec3 LeafShift(glm::vec3 centre) const = 0;
};

class Solution {
 public:
  virtual ~Solution() = default;
  // Radiosity (W/m^2) of the leaf element at parameter (u, v) of `polygon`.
  virtual glm::vec3 RadiosityAt(uint32_t polygon, float u, float v) const = 0;
  // Radiosity at a world point on `polygon` (projected onto its plane).
  virtual glm::vec3 RadiosityAtPoint(uint32_t polygon, glm::vec3 point) const = 0;
  // Calls `visit` for every leaf element, polygon by polygon; a polygon
  // inside a simplified cluster is one patch with the cluster's radiosity.
  virtual void ForEachLeaf(const std::function<void(const LeafPatch&)>& visit) const = 0;
  // The simplified clusters (none unless the solve simplified some).
  virtual void ForEachSimplifiedCluster(const std::function<void(const SimplifiedCluster&)>&) const {}
  // The light of near surfaces gathered again at points of `polygon`
  // (solver/near_field.h); null where the solution keeps none or none of
  // its near links reaches the polygon (then there is nothing to add). Each object
  // serves one thread.
  virtual std::unique_ptr<class NearFieldOfPolygon> NearFieldOf(uint32_t /*polygon*/) const { return nullptr; }
  // Whether it keeps a near field at all (NearFieldOf may still be null for
  // a polygon that no near link reaches): then what a leaf received, less
  // its direct light and its near field, came from far surfaces.
  virtual bool KeepsNearField() const { return false; }
};

}  // namespace hrad
