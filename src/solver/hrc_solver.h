// The standard solver: BFA hierarchical radiosity with clustering, gathering,
// every link stored (the paper's reference, its Table 1). Each iteration runs
// three traversals: refine the links against the current radiosity, gather
// across them, and push-pull the gathered irradiance through the hierarchy.
// Jacobi: every link reads last iteration's radiosity. Gauss-Seidel: links to
// surfaces are gathered during the push, element by element, from the
// radiosity already updated in this sweep (links to clusters stay Jacobi).
#pragma once

#include <memory>
#include <vector>

#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "solver/checkpointer.h"
#include "solver/exposed_radiosity.h"
#include "solver/radiosity_state.h"
#include "solver/solver_common.h"
#include "transport/link.h"
#include "transport/transfer.h"
#include "util/parallel.h"
#include "visibility/visibility.h"

namespace hrad {

class HrcSolver {
 public:
  // REQUIRES: scene validated; scene and visibility outlive the solver.
  HrcSolver(const Scene& scene, const Visibility& visibility, const SolverOptions& options);

  // Run, SaveState, LoadState, Archive, progress, set_elapsed_s: the
  // checkpoint contract of solver/checkpointer.h.
  Status Run(SolveStats& stats, const SolveCallbacks& callbacks, Checkpointer* checkpointer = nullptr);
  Status SaveState(ByteSink& sink);
  Status LoadState(ByteSource& source);
  template <class Ar>
  void Archive(Ar& ar);
  const RunProgress& progress() const { return run_; }
  void set_elapsed_s(double seconds) { run_.elapsed_s = seconds; }

  const Hierarchy& hierarchy() const { return hierarchy_; }
  const RadiosityState& state() const { return state_; }
  const std::vector<Link>& links() const { return links_; }
  // Bytes of the links, of the per-element arrival index built from them,
  // and of what the links' cluster ends send (ExposedRadiosity).
  size_t links_bytes() const {
    return links_.capacity() * sizeof(Link) +
           (element_link_first_.capacity() + element_link_arrivals_.capacity()) * sizeof(uint32_t) +
           exposed_.bytes();
  }
  // Moves the results out (for the Solution object).
  Hierarchy TakeHierarchy() { return std::move(hierarchy_); }
  RadiosityState TakeState() { return std::move(state_); }
  std::vector<Link> TakeLinks() { return std::move(links_); }
  // The scale on what the links delivered in the last iteration (1 without
  // SolverOptions::conserve_delivery).
  glm::vec3 delivery_scale() const { return delivery_scale_; }
  // The pool the solve runs on (SolverOptions::threads).
  ThreadPool& pool() { return *pool_; }

  // The three traversals, public for tests.
  uint64_t Refine();       // returns the number of links refined
  void Gather();
  LeafChange PushPull();   // the change of the leaves' radiosity it made

  // Per element (0 for inner ones): the total coefficient a leaf gathers
  // over its own and its ancestors' links, i.e. its irradiance if every
  // leaf had radiosity 1 (with SolverOptions::level_sums, with the leaves'
  // factors at both ends, as the solve uses them). In a closed enclosure
  // seen whole it is 1 (form factors sum to one); its spread is the
  // solver's form-factor error. Leaves the solver's state as it was.
  std::vector<float> CoefficientSums();
  // SolverOptions::level_sums: per element, whether its hemisphere sees
  // only polygon fronts (1), not (0), or was not looked at (-1).
  const std::vector<float>& coverage() const { return coverage_; }
  // Bytes of the levelling's per-element arrays (coverage and factor; 0 when off).
  size_t level_sums_bytes() const { return (coverage_.capacity() + leaf_scale_.capacity()) * sizeof(float); }

 private:
  enum class Step;
  // `excess` (may be null): the link's power over its threshold.
  // `near_shadow`: the link was split from one whose rays were partly
  // blocked (Link::near_shadow); its power then counts
  // SolverOptions::partial_visibility_weight times.
  Step Decide(NodeId a, NodeId b, const Transfer& transfer, bool near_shadow, double* excess = nullptr) const;
  // The children of `node`, subdividing a leaf element first.
  void ChildrenOf(NodeId node, std::vector<NodeId>& kids);
  // Irradiance the link brings to its b end (to_b) or its a end.
  glm::vec3 Contribution(const Link& link, bool to_b) const;
  // `common`: the smallest cluster holding both ends of the link (ElementFloor).
  bool Splittable(NodeId node, uint32_t common) const;
  glm::vec3 NodeRadiosity(NodeId node) const;
  glm::vec3 PushPullNode(NodeId node, std::vector<DirectionalIrradiance>& dirs, LeafChange& change);
  // from_clusters: irradiance pushed down from clusters (already with this
  // polygon's orientation); from_elements: from the element's ancestors.
  glm::vec3 PushPullElement(uint32_t element, glm::vec3 from_clusters, glm::vec3 from_elements, LeafChange& change);
  void Pull();
  // The radiosity a node emits through a link: a leaf's B times its
  // levelling factor (the pulled values of inner nodes already hold it).
  glm::vec3 SourceRadiosity(NodeId node) const {
    if (node.is_cluster()) return state_.cluster_radiosity[node.index()];
    const uint32_t e = node.index();
    return (leaf_scale_.empty() || !hierarchy_.IsLeaf(e) ? 1.f : leaf_scale_[e]) * state_.element_radiosity[e];
  }
  // Sum levelling (hrc_level_sums.cpp). UnitSums: every leaf's gathered
  // coefficient sum S_k[d] when every leaf emits its factor d (the factors
  // of the receiving leaf not applied); leaves the state as it was.
  std::vector<float> UnitSums();
  glm::vec3 PullUnit(NodeId node);
  // After a refinement: the coverage of new leaves, then the factors d
  // (symmetric Sinkhorn rounds) so that d_k S_k[d] is the polygon's mean
  // raw sum at every closed leaf k.
  void LevelSums();

  const Scene& scene_;
  const Visibility& visibility_;
  SolverOptions options_;
  std::unique_ptr<ThreadPool> own_pool_;  // when options.threads asks for a size of its own
  ThreadPool* pool_;
  Hierarchy hierarchy_;
  TransferEvaluator transfer_;
  RadiosityState state_;
  std::vector<Link> links_;  // by first node, but for the few new ones a Refine() may append (see there)
  // Links arriving at element e (Gauss-Seidel, the leaf correction; empty
  // for a Jacobi gather without it): element_link_arrivals_[i] for i in
  // [first[e], first[e + 1]), each link index << 1 | (1 if e is its b).
  std::vector<uint32_t> element_link_first_;
  std::vector<uint32_t> element_link_arrivals_;
  double epsilon_watts_ = 0.0;  // absolute BFA threshold
  double bound_power_ = 0.0;    // EnergyBoundPower: the runaway test
  double root_power_ = 0.0;     // the root's area x B at the start of Refine(): the scale of EpsilonWatts
  // The BFA threshold of a link between a and b (SolverOptions::local_epsilon).
  double EpsilonWatts(uint32_t common) const;  // for a link whose ends meet in cluster `common`
  ElementFloor floor_;  // the smallest element
  // SolverOptions::level_sums: per element its coverage (see coverage())
  // and its factor d (1 for inner elements); empty when off.
  std::vector<float> coverage_;
  std::vector<float> leaf_scale_;
  ExposedRadiosity exposed_;  // the clusters' samples' radiosity, found at each Gather()
  bool unit_pass_ = false;  // UnitSums() running: the receivers' factors are not applied
  uint64_t rays_ = 0;
  size_t refine_peak_bytes_ = 0;  // largest transient memory of one Refine()
  // The scale on what the links deliver to the leaves (DeliveryScale of the
  // iteration before; 1 for the first), and the least scale of the solve.
  glm::vec3 delivery_scale_{1.f};
  float least_delivery_scale_ = 1.f;
  RunProgress run_;
};

}  // namespace hrad
