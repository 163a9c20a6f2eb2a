// The memory-controlled shooting solver (the paper's contribution, sections
// 4 to 6): unshot radiosity shot across a line-space hierarchy of directed
// links, refined, gathered and pushed-pulled in one traversal of link space
// from the root cluster's self-link; links from sources are never stored,
// links no longer needed are removed, links below a cut-off depth derived
// from the memory budget are used on the fly and not stored, and a
// polygon's subdivision is replaced by its radiosity texture as soon as no
// link refers to it. See doc/shooting.md.
//
// One iteration (Iterate()):
//   for every node R, in a depth-first walk of the element hierarchy from
//   the root, the links arriving at R are decided, gathered (unshot
//   radiosity U of the emitter, read from this iteration's buffer) or split:
//   an emitter split stays at R, a receiver split goes down to R's children;
//   then R's children are walked with R's irradiance added to what they
//   inherit; a leaf reflects it (dB = rho H, B += dB, next U = dB) into its
//   texture; R pulls B and next U up from its children (push-pull exactly
//   once per node, after every link arriving at it was treated); then R's
//   links are finalised in reverse order (children before parents): their
//   coefficients recomputed from their children (section 4.3's formulas and
//   the cluster self-link formula), stored or deleted by the creation
//   criterion, with consistency siblings kept where any sibling is.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hierarchy/cluster_sample_cache.h"
#include "hierarchy/hierarchy.h"
#include "hierarchy/radiosity_texture.h"
#include "hrad/solver.h"
#include "solver/batch_pairs.h"
#include "solver/checkpointer.h"
#include "solver/exposed_unshot.h"
#include "solver/radiosity_state.h"
#include "solver/solver_common.h"
#include "solver/texture_pager.h"
#include "solver/transfer_pages.h"
#include "transport/link_hierarchy.h"
#include "transport/transfer.h"
#include "transport/transfer_cache.h"
#include "util/parallel.h"
#include "visibility/visibility.h"

namespace hrad {

class ShootingSolver {
 public:
  // REQUIRES: scene validated; scene and visibility outlive the solver.
  ShootingSolver(const Scene& scene, const Visibility& visibility, const SolverOptions& options);

  // Run, SaveState, LoadState, Archive, progress, set_elapsed_s: the
  // checkpoint contract of solver/checkpointer.h.
  Status Run(SolveStats& stats, const SolveCallbacks& callbacks, Checkpointer* checkpointer = nullptr);
  Status SaveState(ByteSink& sink);
  Status LoadState(ByteSource& source);
  template <class Ar>
  void Archive(Ar& ar);
  const RunProgress& progress() const { return run_; }
  // Link branches out of core (solver/transfer_pages.h): evaluated
  // transfers are written there and read back instead of evaluated again.
  // `pages` must outlive the solver; null: none.
  // With SolverOptions::page_branches and a budget, the log's share of the
  // pools' budget (TransferPages::ReservedBytes) is taken off
  // budget_bytes() whether or not pages are attached.
  void set_pages(TransferPages* pages) { pages_ = pages; }
  size_t paging_reserve_bytes() const { return paging_reserve_bytes_; }
  // Radiosity textures out of core (solver/texture_pager.h): at most
  // cap_bytes of them resident, the others in `store` (which must outlive
  // the solver). Call before LoadState() and CommittedBytes().
  void PageTextures(storage::PagedStore& store, uint64_t cap_bytes, uint64_t mapped_limit_bytes,
                    EvictionPolicy policy = EvictionPolicy::kLeastRecentlyUsed,
                    double shot_cache_share = TexturePager::kShotCacheShare);
  const TexturePager* texture_pager() const { return texture_pager_.get(); }
  // The end of the solve: the links freed and the pager gone (before
  // TakeTextures()). kLoad: every texture chunk read back first (an error:
  // one that could not be). kKeepPaged: the chunks stay where they are, so
  // that the output stays within the budget; the textures taken must be
  // given a backing on the same store before a stored chunk is read
  // (MakeTextureSolution does).
  enum class Textures { kLoad, kKeepPaged };
  Status FinishSolve(Textures textures = Textures::kLoad);
  uint64_t texture_cap_bytes() const { return texture_pager_ ? texture_pager_->cap_bytes() : 0; }
  void set_elapsed_s(double seconds) { run_.elapsed_s = seconds; }
  // One RefineGatherAndPushPull traversal; returns the largest change of a
  // leaf's radiosity (the largest reflected dB, max channel).
  double Iterate();

  const Hierarchy& hierarchy() const { return hierarchy_; }
  const RadiosityTextures& textures() const { return textures_; }
  const LinkPool& links() const { return links_; }
  // Which of a link's cluster emitter's samples its rays saw (what it sends
  // by: solver/exposed_unshot.h); 0 at a surface emitter, or unknown.
  uint8_t emitter_seen(uint32_t link) const { return emitter_seen_[link]; }
  uint32_t root_link() const { return root_link_; }
  int iteration() const { return iteration_; }
  // Depth below which links are not stored this iteration (huge: none).
  uint32_t cutoff_depth() const { return cutoff_; }

  // The link hierarchy's invariants: every stored link reachable from the
  // root exactly once, no free or dangling child, no stored link from a
  // source after the first iteration, children split one end of their
  // parent, element reference counts matching the links, no link naming a
  // node inside a simplified cluster. "" or the fault.
  std::string CheckLinkHierarchy() const;

  // Bytes, exactly accounted: links (the pool, its per-slot state and the
  // transfer cache),
  // the element hierarchy (elements and the solver's per-element arrays)
  // and the textures; capacities.
  size_t links_bytes() const;
  size_t hierarchy_bytes() const;
  // The least of the budget that is taken before any link is stored: the
  // fixed part (FixedBytes), the hierarchy as built (every input polygon's
  // element and texture root), the transfer cache and the least reserve for
  // links used on the fly (a tenth of the rest). Solve() refuses a budget
  // below it.
  size_t CommittedBytes() const { return fixed_bytes_ + hierarchy_bytes() + cache_.bytes() + budget_bytes_ / 10; }
  // What stays resident for the whole solve and is not the visibility
  // structure's: the clusters, their state and the scene's materials (the
  // scene's positions and indices are Embree's vertex and index buffers,
  // shared: Visibility::bytes() does not count them). SolverOptions::
  // memory_budget_bytes covers it; the pools get the rest, budget_bytes().
  size_t FixedBytes() const;
  // The pools' budget: SolverOptions::memory_budget_bytes less FixedBytes()
  // (0: no budget; 1 where the fixed part alone is past it).
  size_t budget_bytes() const { return budget_bytes_; }
  size_t texture_bytes() const { return textures_.bytes(); }
  // The textures as the budget counts them: with a pager, what never
  // leaves memory, the chunks' cap and what of the store may stay mapped
  // (a constant, so that the budget's decisions do not
  // depend on which chunks happen to be in memory, and a resumed solve
  // takes the same ones); without, their bytes.
  size_t TextureBudgetBytes() const {
    return texture_pager_ ? textures_.fixed_bytes() + texture_pager_->cap_bytes() + texture_pager_->mapped_limit_bytes()
                          : textures_.bytes();
  }
  size_t cluster_state_bytes() const {
    return (cluster_b_.capacity() + cluster_u_.capacity() + simplified_next_u_.capacity()) * sizeof(glm::vec3) +
           simplified_.capacity() +
           outermost_simplified_.capacity() * sizeof(uint32_t) +
           self_transfer_.capacity() * sizeof(SelfTransfer) +
           sample_cache_slots_ * ClusterSampleCache::SlotBytes() + exposed_.bytes();
  }
  // What the pools' budget holds: the bytes allocated for links (with the
  // cache), elements and textures, i.e. links_bytes() + hierarchy_bytes();
  // with FixedBytes(), what SolverOptions::memory_budget_bytes holds.
  size_t ResidentBytes() const;
  size_t resident_peak_bytes() const { return resident_peak_; }

  // The clusters simplified for SolverOptions::simplify_view, and for every
  // input polygon the index of the one that holds it (kNoChild: none).
  bool IsSimplified(uint32_t cluster) const { return !simplified_.empty() && simplified_[cluster] != 0; }
  void SimplifiedOutput(std::vector<SimplifiedCluster>& clusters, std::vector<uint32_t>& polygon_cluster) const;
  uint64_t simplified_polygons() const { return simplified_polygons_; }
  uint64_t simplified_clusters() const { return outermost_simplified_.size(); }
  // Links gathered whole at a measured overlap (HierLink::overlap_measured),
  // over the solve.
  uint64_t overlap_gathers() const { return overlap_gathers_; }

  Hierarchy TakeHierarchy() { return std::move(hierarchy_); }
  RadiosityTextures TakeTextures() { return std::move(textures_); }

 private:
  struct Item {
    uint32_t link;
    uint32_t depth;  // in the link hierarchy; the root self-link is 0
  };
  struct Gathered {
    glm::vec3 h{0.f};        // at an element
    glm::vec3 uniform{0.f};  // at a cluster, from its self-link: every contained surface alike
    std::vector<DirectionalIrradiance> dirs;  // at a cluster, from other nodes
  };
  // Per subdivided element: the node, its cached area, its texture node and
  // its reference count.
  static constexpr size_t kElementBytes = sizeof(ElementNode) + sizeof(float) + 2 * sizeof(uint32_t);
  // Per link slot: the link, its free-list entry and flag, and its three
  // bytes of traversal state (visit, kept, cost).
  static constexpr size_t kLinkBytes = sizeof(HierLink) + sizeof(uint32_t) + 4;
  enum class Step : uint8_t { kGather, kSplitSelf, kSplitReceiver, kSplitEmitter };
  enum Visit : uint8_t { kNotVisited = 0, kGathered = 1, kRefined = 2, kSkipped = 3 };

  // `epsilon_watts`, if not null: the threshold it compared with (that of
  // every child the link's split makes, whose ends meet in the same cluster).
  Step Decide(const HierLink& link, double* epsilon_watts = nullptr) const;
  // Decide()'s two wishes, apart from whether the ends can split: a link
  // whose coefficient is not known (must_refine) refined blind, and the
  // BFA on `link.unoccluded`. `power`: CarriedPower(link); `epsilon_watts`:
  // EpsilonWatts() of its ends. A link that wants refinement is refined
  // wherever an end can split, so the visibility of a fresh one is not
  // needed until it cannot (EvaluateFresh defers its rays).
  bool RefinesBlind(const HierLink& link, double power, double epsilon_watts) const;
  bool WantsRefinement(const HierLink& link, double power, double epsilon_watts) const {
    return RefinesBlind(link, power, epsilon_watts) || power * static_cast<double>(link.unoccluded) > epsilon_watts;
  }
  // A link's deferred visibility: TransferEvaluator::kDeferredVisibility,
  // or kDeferredReversed where the link's transfer is its reverse's (the
  // rays that one would cast). ResolveVisibility finds it and counts its rays.
  static constexpr float kDeferredReversed = 3.f;
  static bool Deferred(float visibility) { return visibility > 1.5f; }
  // Link `id`'s visibility, if deferred, and the samples its rays saw
  // (its emitter's kept in emitter_seen_; none if it was not deferred).
  // Thread-safe for distinct links.
  TransferEvaluator::SeenSamples ResolveVisibility(uint32_t id, uint32_t* rays);
  // The power a link (not a self-link) would carry per unit coefficient,
  // this shot's and those to come: the BFA oracle is this times unoccluded.
  double CarriedPower(const HierLink& link) const;
  // The same with MaxChannel(Unshot(link.emitter)) given (read once for a
  // split's children that share their emitter).
  double CarriedPower(const HierLink& link, float emitter_unshot) const;
  double ShotRatio() const { return shot_ratio_; }
  // The split that the link's stored children show, or `decided` if none.
  Step StoredSplit(const HierLink& link, Step decided) const;
  // Makes the link's children for `step` (stored ones reused, missing ones
  // allocated; new ones but self-links appended to `fresh` for evaluation)
  // and returns them with the index of their receiver among the children
  // of the link's receiver (-1 for an emitter split).
  // `epsilon_watts`: Decide()'s for the link, its children's threshold; each
  // new link's (CarriedPower, epsilon_watts) goes to fresh_power_ beside it.
  void Expand(uint32_t id, Step step, double epsilon_watts, std::vector<std::pair<uint32_t, int>>& out,
              std::vector<uint32_t>& fresh);
  void EvaluateFresh(std::vector<uint32_t>& fresh);
  // The traversal enters its next position (a cluster, a simplified one
  // or an input polygon): the log's order (transfer_pages.h).
  void EnterPosition() {
    if (pages_) pages_->Enter(position_);
    ++position_;
  }
  uint64_t NodeKey(NodeId n) const;  // for the transfer cache
  void Arrive(NodeId receiver, std::vector<Item>& work, std::vector<std::vector<Item>>& down, Gathered& g);
  void GatherLink(uint32_t id, Gathered& g);
  void Finalize(const std::vector<Item>& work);
  bool Creatable(const HierLink& link, uint32_t depth) const;
  bool IsEmpty(const HierLink& link) const { return !link.is_self() && !(link.unoccluded > 0.f) && !link.must_refine(); }

  void ShootCluster(uint32_t c, std::vector<Item>& work, std::vector<DirectionalIrradiance>& dirs, glm::vec3 uniform);
  // Returns whether a link refers to `e` or below after its links are final.
  bool ShootElement(uint32_t e, std::vector<Item>& work, glm::vec3 inherited);
  bool CollapseUnreferenced(uint32_t e);
  // Cluster simplification (section 5.3), after the first iteration.
  void SimplifyClusters();
  // Calls on_cluster(x) for `c` and every cluster below it, on_polygon(p)
  // for every input polygon below it.
  template <typename OnCluster, typename OnPolygon>
  void WalkCluster(uint32_t c, OnCluster on_cluster, OnPolygon on_polygon) const;
  double ProjectedPixels(uint32_t cluster) const;
  void ShootSimplified(uint32_t c, std::vector<Item>& work, const std::vector<DirectionalIrradiance>& dirs,
                       glm::vec3 uniform);

  uint32_t NewLink(const HierLink& link);
  void FreeLink(uint32_t id);           // and its stored subtree
  void FreeChildren(uint32_t id);
  // Every cluster's unshot radiosity from its contents', bottom up: its
  // polygons' roots (RadiosityTextures::unshot) and its child clusters'
  // (a simplified one's its own). At the start and after each swap.
  void PullUnshot();
  void ChildrenOf(NodeId node, std::vector<NodeId>& kids);
  // `common`: the smallest cluster holding both ends of the link (ElementFloor).
  bool Splittable(NodeId node, uint32_t common) const;
  // What splitting leaf element `e` now would add to the hierarchy's bytes
  // by its pools' growth (elements, textures, this solver's arrays).
  size_t SubdivisionGrowthBytes(uint32_t e) const;
  bool IsSource(NodeId node) const;
  glm::vec3 Unshot(NodeId node) const;
  TexelId TextureOf(uint32_t e) const {
    if (e < polygons_) return RadiosityTextures::Root(e);
    return {hierarchy_.polygon_of(e) / RadiosityTextures::kPolygonsPerChunk, element_texture_[e - polygons_]};
  }

  bool Referenced(uint32_t e) const { return e >= polygons_ && refs_[e - polygons_] > 0; }
  void Reference(NodeId node, int change);  // counts links naming a subdivided element
  void NoteResident();
  void EstimateCutoff();
  // The live links (not the pool's capacity), the cache and the hierarchy.
  size_t LiveBytes() const;
  // Bytes of the budget kept for the links used on the fly (not stored).
  size_t OnTheFlyReserve() const;

  const Scene& scene_;
  SolverOptions options_;
  std::unique_ptr<ThreadPool> own_pool_;
  ThreadPool* pool_;
  Hierarchy hierarchy_;
  TransferEvaluator transfer_;
  RadiosityTextures textures_;
  LinkPool links_;
  TransferCache cache_;  // reciprocity across the traversal; its bytes are the budget's
  uint32_t root_link_ = kNoLink;
  BlockVector<uint8_t> visit_, kept_;      // per link slot, during an iteration
  // Per link slot: what its transfer cost to find when it was last found
  // (point kernels + kRayCost x rays; a cache hit its class's cost); for
  // a link refined this iteration, its children's together: the cache
  // ranks by it. Encoded in a byte (solver/link_cost.h).
  BlockVector<uint8_t> cost_;
  // Per link slot with a cluster emitter: which of its samples the link's
  // unblocked rays left from (Transfer::emitter_seen; 0: unknown, the
  // cluster's mean is sent); what it sends is scaled by exposed_.
  BlockVector<uint8_t> emitter_seen_;
  ExposedUnshot exposed_;
  // Per element slot past the input polygons (polygon p is element p and
  // texture node p): its texture node, and how many links name it.
  uint32_t polygons_ = 0;
  BlockVector<uint32_t> element_texture_;
  BlockVector<uint32_t> refs_;
  // Per cluster: the unshot radiosity it shoots, its contents' area-weighted
  // mean (PullUnshot); with a simplification view only, its radiosity and,
  // for a simplified cluster, what it gathered for the next shot (its
  // contents are no longer shot).
  std::vector<glm::vec3> cluster_b_, cluster_u_, simplified_next_u_;
  // Per cluster, its self-link's transfer (the mean irradiance over its
  // surfaces per unit of its own unshot radiosity), recorded whenever that
  // link is refined: a self-link made again (not stored) starts from it
  // instead of being refined blind, and a simplified cluster keeps it.
  // unoccluded < 0: never measured.
  struct SelfTransfer {
    float unoccluded = -1.f;
    float visibility = 1.f;
  };
  std::vector<SelfTransfer> self_transfer_;
  uint32_t sample_cache_slots_ = 0;  // the clusters' sample cache's, all threads' (under a budget)
  // With a simplification view, per cluster: whether it was simplified.
  std::vector<uint8_t> simplified_;
  std::vector<uint32_t> outermost_simplified_;  // the clusters shot as elements, top down
  uint64_t simplified_polygons_ = 0;
  int iteration_ = 0;
  double epsilon_watts_ = 0.0;
  double root_unshot_power_ = 0.0;  // the root's area x unshot this shot: the scale of EpsilonWatts
  double EpsilonWatts(NodeId receiver, NodeId emitter) const {
    return EpsilonWatts(hierarchy_.CommonCluster(receiver, emitter));
  }
  double EpsilonWatts(uint32_t common) const;  // for a link whose ends meet in cluster `common`
  ElementFloor floor_;  // the smallest element
  double max_delta_ = 0.0;
  double reflected_power_ = 0.0;  // this iteration's shot (W, largest channel)
  // What this shot delivers to the surfaces (W a channel, before the
  // scale), and the scale on it (ShotDelivery, solver_common.h).
  glm::dvec3 delivered_power_{0.0};
  ShotDelivery delivery_;
  // The two last shots' powers (the sources' emission for the first), and
  // the factor 1 / (1 - their ratio) on the power that a link carries.
  double shot_before_ = 0.0, shot_last_ = 0.0, to_come_ = 1.0;
  double shot_ratio_ = 1.0;  // shot_last_ / shot_before_ in [0, 0.9]; 1 until the second shot
  double emitted_power_ = 0.0;
  double bound_power_ = 0.0;  // EnergyBoundPower: the runaway test
  uint32_t cutoff_ = UINT32_MAX;
  uint32_t min_cutoff_ = UINT32_MAX;  // the shallowest cut-off of the solve
  std::vector<uint64_t> demand_, last_demand_;  // links that want storing, per depth
  // The most links alive at once in this traversal, and in the last one
  // the most beyond those it stored (the links used on the fly).
  size_t live_peak_ = 0, transient_links_ = 0;
  uint64_t rays_ = 0;
  uint64_t overlap_gathers_ = 0;
  // EvaluateFresh()'s scratch (the links to evaluate, as places in its
  // fresh list; the reverses of others in the batch; the batch's pairs).
  std::vector<uint32_t> scratch_todo_;
  std::vector<uint32_t> scratch_cost_;  // per todo link, what its evaluation cost (TransferCache::Store)
  std::vector<uint8_t> scratch_receiver_seen_;  // per todo link, Transfer::receiver_seen
  std::vector<std::pair<uint32_t, uint32_t>> scratch_mirrored_;
  BatchPairs scratch_batch_;
  std::vector<std::pair<uint64_t, uint64_t>> scratch_keys_;  // per fresh link, its two place keys
  size_t resident_peak_ = 0;
  size_t fixed_bytes_ = 0;   // FixedBytes() once the clusters' state is made
  size_t budget_bytes_ = 0;  // budget_bytes()
  size_t paging_reserve_bytes_ = 0;
  RunProgress run_;
  TransferPages* pages_ = nullptr;
  std::unique_ptr<TexturePager> texture_pager_;
  uint32_t position_ = 0;  // the traversal's next position this shot
  std::vector<uint8_t> scratch_found_;  // per todo link, whether a page gave it
  std::vector<std::pair<double, double>> fresh_power_;  // per fresh link (Expand), CarriedPower and EpsilonWatts
  std::vector<uint32_t> scratch_resolve_;                 // fresh cache hits whose deferred visibility is needed
  std::vector<uint32_t> scratch_mirror_;                  // per todo link, the place in fresh of its mirror
};

}  // namespace hrad
