#include "solver/hrc_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <initializer_list>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "solver/leaf_correction.h"
#include "solver/solver_common.h"
#include "transport/clear_shaft.h"
#include "util/block_vector.h"
#include "util/check.h"
#include "util/parallel.h"

namespace hrad {

HrcSolver::HrcSolver(const Scene& scene, const Visibility& visibility, const SolverOptions& options)
    : scene_(scene),
      visibility_(visibility),
      options_(options),
      hierarchy_(scene, HierarchyOptions{.seed = options.seed, .directional_clusters = true, .cached_normals = true}),
      transfer_(hierarchy_, &visibility, MakeTransferOptions(options)) {
  if (options.threads > 0) own_pool_ = std::make_unique<ThreadPool>(options.threads);
  pool_ = own_pool_ ? own_pool_.get() : &ThreadPool::Default();
  epsilon_watts_ = options.epsilon * EmittedPower(scene);
  bound_power_ = EnergyBoundPower(scene);
  floor_ = ElementFloor(options, visibility.offset());
  // Initial radiosity: the emission, pulled up the (unsubdivided) hierarchy.
  state_.element_radiosity.resize(hierarchy_.element_count());
  state_.element_irradiance.assign(hierarchy_.element_count(), glm::vec3(0.f));
  state_.element_correction.assign(hierarchy_.element_count(), 1.f);
  for (size_t e = 0; e < hierarchy_.element_count(); ++e)
    state_.element_radiosity[e] = scene.MaterialOf(hierarchy_.element(static_cast<uint32_t>(e)).polygon).emission;
  state_.cluster_radiosity.assign(hierarchy_.cluster_count(), glm::vec3(0.f));
  if (options.level_sums) {
    coverage_.assign(hierarchy_.element_count(), -1.f);
    leaf_scale_.assign(hierarchy_.element_count(), 1.f);
  }
  Pull();
  // Everything starts as the root's self-link.
  links_.push_back(Link::Make(hierarchy_.root(), hierarchy_.root(), 0.f, 1.f, 0.f, 0, 0));  // refined before use
}

double HrcSolver::EpsilonWatts(uint32_t c) const {
  if (!options_.local_epsilon || !(root_power_ > 0.0)) return epsilon_watts_;
  const double power = static_cast<double>(hierarchy_.cluster(c).area * MaxChannel(state_.cluster_radiosity[c]));
  return epsilon_watts_ * std::min(1.0, power / root_power_);
}

bool HrcSolver::Splittable(NodeId node, uint32_t common) const {
  if (node.is_cluster()) return hierarchy_.cluster(node.index()).child_count > 0;
  return floor_.AllowsSplit(hierarchy_, node.index(), common);
}

glm::vec3 HrcSolver::NodeRadiosity(NodeId node) const {
  return node.is_cluster() ? state_.cluster_radiosity[node.index()] : state_.element_radiosity[node.index()];
}

// What refinement does with one candidate link.
enum class HrcSolver::Step { kKeep, kSplitSelf, kSplitA, kSplitB };

HrcSolver::Step HrcSolver::Decide(NodeId a, NodeId b, const Transfer& transfer, bool near_shadow, double* excess) const {
  if (a == b) return a.is_cluster() ? Step::kSplitSelf : Step::kKeep;  // a planar element does not light itself
  // BFA on the larger of the two directions' powers (unoccluded coupling: see
  // Transfer::coupling_area).
  const float rho_a = MaxChannel(hierarchy_.Reflectance(a)), rho_b = MaxChannel(hierarchy_.Reflectance(b));
  const float b_a = MaxChannel(NodeRadiosity(a)), b_b = MaxChannel(NodeRadiosity(b));
  double bfa = static_cast<double>(transfer.coupling_area * std::max(rho_a * b_b, rho_b * b_a));
  // A shadow's edge may cross the link (SolverOptions::partial_visibility_
  // weight). Told by its parent's rays, not its own: a link whose own rays
  // decided it would be kept only where they all passed or all were
  // blocked, an estimate biased away from the partial values it refines
  // (a closed furnished room then gained 0.7% of its light).
  if (near_shadow) bfa *= options_.partial_visibility_weight;
  const uint32_t common = hierarchy_.CommonCluster(a, b);
  const double threshold = EpsilonWatts(common);
  if (excess != nullptr) *excess = threshold > 0.0 ? bfa / threshold : HUGE_VAL;
  bool want = transfer.must_refine || bfa > threshold;
  if (!want && options_.variation_tolerance > 0.0 && !a.is_cluster()) {
    // Receiver-relative test on the coefficient's spread over `a`.
    const float error = rho_a * b_b * transfer.variation;
    const float share = rho_a * b_b * transfer.coefficient;
    const float b_r = std::max(b_a, share);
    const double error_power = static_cast<double>(error * hierarchy_.NodeArea(a));
    want = error_power > options_.epsilon_floor * epsilon_watts_ &&
           static_cast<double>(error) > options_.variation_tolerance * static_cast<double>(b_r);
  }
  const bool split_a = Splittable(a, common), split_b = Splittable(b, common);
  if (!want || (!split_a && !split_b)) return Step::kKeep;
  // Split the larger side (a cluster before an element when the model fails).
  if (split_a != split_b) return split_a ? Step::kSplitA : Step::kSplitB;
  if (transfer.must_refine && a.is_cluster() != b.is_cluster()) return a.is_cluster() ? Step::kSplitA : Step::kSplitB;
  return hierarchy_.Radius(a) >= hierarchy_.Radius(b) ? Step::kSplitA : Step::kSplitB;
}

void HrcSolver::ChildrenOf(NodeId node, std::vector<NodeId>& kids) {
  kids.clear();
  if (node.is_cluster()) {
    auto c = hierarchy_.children(hierarchy_.cluster(node.index()));
    kids.assign(c.begin(), c.end());
    return;
  }
  const uint32_t first = hierarchy_.IsLeaf(node.index()) ? hierarchy_.Subdivide(node.index())
                                                         : hierarchy_.element(node.index()).first_child;
  for (uint32_t k = 0; k < 4; ++k) kids.push_back(NodeId::Element(first + k));
  // New elements start with their parent's radiosity.
  const glm::vec3 parent_b = state_.element_radiosity[node.index()];
  state_.element_radiosity.resize(hierarchy_.element_count(), parent_b);
  state_.element_irradiance.resize(hierarchy_.element_count(), glm::vec3(0.f));
  state_.element_correction.resize(hierarchy_.element_count(), 1.f);
  if (!leaf_scale_.empty()) {  // the children start from their parent's factor
    const float parent_scale = leaf_scale_[node.index()];
    leaf_scale_[node.index()] = 1.f;
    leaf_scale_.resize(hierarchy_.element_count(), parent_scale);
    for (NodeId k : kids) leaf_scale_[k.index()] = parent_scale;
    coverage_.resize(hierarchy_.element_count(), -1.f);
  }
}

namespace {

// Moves `runs` (in that order) into `out` (empty; reserved by the caller)
// ordered by their links' first node, each node's links in the order they
// come: what a stable sort by NodeId::raw() gives (elements, then
// clusters), by counting, in O(links + nodes), with no buffer beside the
// arrays but a count a node. The runs are emptied.
void PlaceByFirstNode(std::initializer_list<BlockVector<Link>*> runs, size_t elements, size_t clusters,
                      std::vector<Link>& out) {
  auto slot = [elements](NodeId n) { return n.is_cluster() ? elements + n.index() : size_t{n.index()}; };
  std::vector<uint32_t> next_slot(elements + clusters + 1, 0);
  size_t total = 0;
  for (const BlockVector<Link>* run : runs) {
    for (size_t i = 0; i < run->size(); ++i) ++next_slot[slot((*run)[i].a) + 1];
    total += run->size();
  }
  for (size_t k = 1; k < next_slot.size(); ++k) next_slot[k] += next_slot[k - 1];
  out.resize(total);  // from empty, within its capacity
  for (BlockVector<Link>* run : runs) {
    for (size_t i = 0; i < run->size(); ++i) out[next_slot[slot((*run)[i].a)]++] = (*run)[i];
    *run = {};
  }
}

}  // namespace

uint64_t HrcSolver::Refine() {
  root_power_ = static_cast<double>(hierarchy_.cluster(0).area * MaxChannel(state_.cluster_radiosity[0]));
  // Breadth first: decide every candidate (parallel), subdivide (serial,
  // cheap), then evaluate all the new pairs' transfers at once (parallel,
  // where the form factors and rays cost), and repeat with those pairs as
  // candidates. The hierarchy changes only in the serial half, so the
  // decisions and the evaluation read it safely.
  struct Candidate {
    NodeId a, b;
    Transfer transfer;
    // Nothing stands between the two surface ends (ShaftIsClear), so
    // neither between any of their sub-elements: their links cast no ray.
    bool clear = false;
    // Split from a link whose rays were partly blocked (Link::near_shadow).
    bool near_shadow = false;
  };
  // Polygons within a tenth of the visibility offset of the shaft count as
  // touching it: above the corners' rounding, far below what a ray resolves.
  const float shaft_tolerance = 0.1f * visibility_.offset();
  // Links at least this many times over their threshold are worth a proof
  // (bench: the Cornell box at 1e-5 casts 1.31 M rays instead of 2.59 M in
  // 0.58 s instead of 0.66; at 16, 1.50 M in 0.60 s; SH's time is the same
  // within its noise at 0, 4 and 16, and at 0 it tests 253 K links, 26%
  // of them clear, for 15% fewer rays).
  constexpr double kProofExcess = 4.0;
  // Work lists of at most kBlock candidates on a stack, the last one pushed
  // refined first: the links are taken a block at a time, and the pairs a
  // block expands into are pushed back in blocks. The frontier in memory is
  // then a few blocks per level, not every link copied at once (at twice a
  // link's size) nor the whole breadth of the first refinement from the
  // root, which made refinement's transient memory several times the links'.
  constexpr size_t kBlock = size_t{1} << 14;
  std::vector<std::vector<Candidate>> stack;
  std::vector<Candidate> work, pairs;
  std::vector<Step> steps;
  // The old links kept stay in links_, moved down in place over those that
  // were split (`kept` of them, in their order). The new
  // links kept go to `fresh`, in blocks: growing it copies nothing, and
  // what it reserves past its size is not resident (util/block_vector.h).
  // Why: once refinement settles, an iteration keeps nearly every link;
  // copying them all into a new array cost more than deciding them (SH's
  // default solve: 280 ms an iteration, most of it in the stores and the
  // page faults of a fresh array).
  size_t kept = 0;
  BlockVector<Link> fresh;
  std::vector<NodeId> kids;
  uint64_t refined = 0;
  auto push_blocks = [&](std::vector<Candidate>& list) {
    for (size_t begin = 0; begin < list.size(); begin += kBlock)
      stack.emplace_back(list.begin() + static_cast<long>(begin),
                         list.begin() + static_cast<long>(std::min(list.size(), begin + kBlock)));
  };
  size_t taken = 0;  // links_ moved to the stack so far
  while (taken < links_.size() || !stack.empty()) {
    const bool old_links = stack.empty();  // work from links_ (taken in order), else new pairs
    if (old_links) {
      work.clear();
      for (; taken < links_.size() && work.size() < kBlock; ++taken) {
        const Link& l = links_[taken];
        Transfer t;
        t.coefficient = l.unoccluded * l.visibility;
        t.unoccluded = l.unoccluded;
        t.visibility = l.visibility;
        t.variation = l.variation();
        t.receiver_seen = l.seen(false), t.emitter_seen = l.seen(true);
        t.coupling_area = -1.f;  // EffectiveArea x unoccluded, found with the decision below
        work.push_back({l.a, l.b, t, false, l.near_shadow()});
      }
    } else {
      work = std::move(stack.back());
      stack.pop_back();
    }
    // The decisions in parallel: Decide reads the hierarchy and the
    // radiosity, which only the serial half below changes (a block's
    // decisions never depend on its own subdivisions: a split's children
    // are decided in a later block). On SH's default solve the serial
    // decisions were 90 ns a link, each iteration over every link.
    steps.resize(work.size());
    pool_->ParallelFor(work.size(), 512, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        Candidate& c = work[i];
        if (c.transfer.coupling_area < 0.f)
          c.transfer.coupling_area = EffectiveArea(hierarchy_, c.a, c.b) * c.transfer.unoccluded;
        double excess = 0.0;
        steps[i] = Decide(c.a, c.b, c.transfer, c.near_shadow, &excess);
        // A split surface pair whose rays all passed, and whose power is far
        // enough over its threshold that many links will come below it: try
        // to prove that none of them needs rays, once, here in parallel. (A
        // proof costs a walk of the clusters near the shaft, about ten
        // rays' worth on SH; a link just over its threshold is split once.)
        if (options_.clear_shafts && !c.clear && (steps[i] == Step::kSplitA || steps[i] == Step::kSplitB) &&
            !c.a.is_cluster() && !c.b.is_cluster() && c.transfer.visibility >= 1.f &&
            options_.visibility_samples > 0 && excess >= kProofExcess)
          c.clear = ShaftIsClear(hierarchy_, c.a.index(), c.b.index(), shaft_tolerance);
      }
    });
    pairs.clear();
    // Two surfaces facing away from each other (TransferEvaluator::FacesAway)
    // would be evaluated to exactly 0 and dropped: they are not made.
    auto pair = [&](NodeId a, NodeId b, bool clear, bool near_shadow) {
      if (a != b && !a.is_cluster() && !b.is_cluster() && transfer_.FacesAway(a.index(), b.index())) return;
      pairs.push_back({a, b, {}, clear, near_shadow});
    };
    for (size_t w = 0; w < work.size(); ++w) {
      const Candidate& c = work[w];
      rays_ += c.transfer.rays;
      const bool partly_blocked = c.transfer.visibility > 0.f && c.transfer.visibility < 1.f;
      switch (steps[w]) {
        case Step::kKeep:
          if (c.a != c.b && c.transfer.unoccluded > 0.f) {
            const Link l = Link::Make(c.a, c.b, c.transfer.unoccluded, c.transfer.visibility, c.transfer.variation,
                                      c.transfer.receiver_seen, c.transfer.emitter_seen, c.near_shadow);
            // kept <= taken - work.size() + w: the slot was read into `work` already.
            if (old_links) {
              links_[kept++] = l;
            } else {
              fresh.push_back(l);
            }
          }
          break;
        case Step::kSplitSelf:  // one link per pair of children, and their self-links
          ++refined;
          ChildrenOf(c.a, kids);
          for (size_t i = 0; i < kids.size(); ++i)
            for (size_t j = i; j < kids.size(); ++j) pair(kids[i], kids[j], false, partly_blocked);
          break;
        case Step::kSplitA:
          ++refined;
          ChildrenOf(c.a, kids);
          for (NodeId k : kids) pair(k, c.b, c.clear, partly_blocked);
          break;
        case Step::kSplitB:
          ++refined;
          ChildrenOf(c.b, kids);
          for (NodeId k : kids) pair(c.a, k, c.clear, partly_blocked);
          break;
      }
    }
    pool_->ParallelFor(pairs.size(), 16, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i)
        if (pairs[i].a != pairs[i].b) pairs[i].transfer = transfer_.Evaluate(pairs[i].a, pairs[i].b, pairs[i].clear);
    });
    push_blocks(pairs);
    // Transient memory: the work lists and the stack, the links being built and the old ones.
    size_t stacked = 0;
    for (const auto& b : stack) stacked += b.capacity();
    const size_t transient = (work.capacity() + pairs.capacity() + stacked) * sizeof(Candidate) +
                             (fresh.capacity() + links_.capacity()) * sizeof(Link);
    refine_peak_bytes_ = std::max(refine_peak_bytes_, transient);
  }
  // Every old link was taken. A few new links (at most an eighth of those
  // kept) go after the old ones, unsorted; more, and all are placed by
  // first node again (the gather then writes a node's sums in one run),
  // the old ones copied out first so that their array takes the result.
  // Either way the order is a function of this refinement alone (a resumed
  // solve repeats it). Where the array lacks the room, it goes before a
  // larger one is made, with a quarter to spare: a fresh array's pages are
  // each a fault and a zeroing in the kernel when first written (SH's
  // default solve: 380 K faults, a sixth of its main thread's samples),
  // while the spare pages stay untouched, and not resident, until links
  // fill them. (The spare capacity is counted in links_bytes(), as
  // reserved memory.)
  const size_t total = kept + fresh.size();
  if (fresh.size() <= kept / 8) {
    links_.resize(kept);
    if (links_.capacity() < total) {
      std::vector<Link> larger;
      larger.reserve(total + total / 4);
      larger.assign(links_.begin(), links_.end());
      refine_peak_bytes_ =
          std::max(refine_peak_bytes_, (links_.capacity() + larger.capacity() + fresh.capacity()) * sizeof(Link));
      links_ = std::move(larger);
    }
    for (size_t i = 0; i < fresh.size(); ++i) links_.push_back(fresh[i]);
    return refined;
  }
  BlockVector<Link> old;
  old.reserve(kept);
  for (size_t i = 0; i < kept; ++i) old.push_back(links_[i]);
  links_.clear();
  if (links_.capacity() < total) {
    links_ = {};
    links_.reserve(total + total / 4);
  }
  refine_peak_bytes_ =
      std::max(refine_peak_bytes_, (old.capacity() + fresh.capacity() + links_.capacity()) * sizeof(Link));
  PlaceByFirstNode({&old, &fresh}, hierarchy_.element_count(), hierarchy_.cluster_count(), links_);
  return refined;
}

glm::vec3 HrcSolver::Contribution(const Link& l, bool to_b) const {
  const float k = l.unoccluded * l.visibility;
  // A cluster sends its mean radiosity scaled to the samples this link's
  // rays saw (solver/exposed_radiosity.h).
  const NodeId emitter = to_b ? l.a : l.b;
  const float sent = emitter.is_cluster() ? k * exposed_.Ratio(emitter.index(), l.seen(!to_b)) : k;
  if (!to_b) return sent * SourceRadiosity(l.b);
  return ReverseCoefficient(hierarchy_, sent, l.a, l.b) * SourceRadiosity(l.a);
}

void HrcSolver::Gather() {
  const bool jacobi = options_.gather == GatherMethod::kJacobi;
  exposed_.Update(hierarchy_, state_.element_radiosity, *pool_);
  std::fill(state_.element_irradiance.begin(), state_.element_irradiance.end(), glm::vec3(0.f));
  // Each link arrives at both ends. Count the arrivals per cluster and per
  // element, then place them (CSR): clusters get directional irradiance,
  // elements the link and side to gather during the push (Gauss-Seidel) or
  // to correct (the leaf correction). A Jacobi gather without the leaf
  // correction needs no element list: SH's default solve placed 6 M
  // arrivals an iteration for nothing (24 MB, written at random).
  const bool arrivals = !jacobi || options_.leaf_correction;
  const size_t ne = hierarchy_.element_count(), nc = hierarchy_.cluster_count();
  if (arrivals) {
    element_link_first_.assign(ne + 1, 0);
  } else if (!element_link_first_.empty() || !element_link_arrivals_.empty()) {
    element_link_first_ = {};
    element_link_arrivals_ = {};
  }
  state_.cluster_first.assign(nc + 1, 0);
  auto count = [&](NodeId n) {
    if (n.is_cluster()) {
      ++state_.cluster_first[n.index() + 1];
    } else if (arrivals) {
      ++element_link_first_[n.index() + 1];
    }
  };
  for (const Link& l : links_) count(l.a), count(l.b);
  if (arrivals)
    for (size_t e = 0; e < ne; ++e) element_link_first_[e + 1] += element_link_first_[e];
  for (size_t c = 0; c < nc; ++c) state_.cluster_first[c + 1] += state_.cluster_first[c];
  state_.cluster_irradiance.resize(state_.cluster_first[nc]);
  element_link_arrivals_.resize(arrivals ? element_link_first_[ne] : 0);
  std::vector<uint32_t> fill_c(state_.cluster_first.begin(), state_.cluster_first.end() - 1);
  std::vector<uint32_t> fill_e;
  if (arrivals) fill_e.assign(element_link_first_.begin(), element_link_first_.end() - 1);
  for (uint32_t i = 0; i < links_.size(); ++i) {
    const Link& l = links_[i];
    for (bool to_b : {false, true}) {
      const NodeId receiver = to_b ? l.b : l.a, emitter = to_b ? l.a : l.b;
      if (!receiver.is_cluster()) {
        if (arrivals) element_link_arrivals_[fill_e[receiver.index()]++] = i << 1 | (to_b ? 1u : 0u);
        if (jacobi) state_.element_irradiance[receiver.index()] += Contribution(l, to_b);
        continue;
      }
      // Clusters gather from last iteration's radiosity in both methods.
      glm::vec3 d = hierarchy_.Center(emitter) - hierarchy_.Center(receiver);
      const float len = glm::length(d);
      state_.cluster_irradiance[fill_c[receiver.index()]++] = {len > 0.f ? d / len : glm::vec3(0.f),
                                                               Contribution(l, to_b)};
    }
  }
}

glm::vec3 HrcSolver::PushPullElement(uint32_t e, glm::vec3 from_clusters, glm::vec3 from_elements,
                                     LeafChange& change) {
  if (options_.gather == GatherMethod::kGaussSeidel && !element_link_first_.empty()) {
    // Gather now, from the radiosity as updated so far in this sweep.
    glm::vec3 own(0.f);
    for (uint32_t i = element_link_first_[e]; i < element_link_first_[e + 1]; ++i) {
      const uint32_t arrival = element_link_arrivals_[i];
      own += Contribution(links_[arrival >> 1], (arrival & 1u) != 0);
    }
    state_.element_irradiance[e] = own;
  }
  const ElementNode& el = hierarchy_.element(e);
  if (el.first_child == kNoChild) {
    glm::vec3 h = from_clusters + state_.element_irradiance[e] + state_.element_correction[e] * from_elements;
    const float scale = leaf_scale_.empty() ? 1.f : leaf_scale_[e];
    if (!unit_pass_) {
      h *= scale;
      change.delivered += static_cast<double>(hierarchy_.Area(e)) * glm::dvec3(h);
      h *= delivery_scale_;
    }
    const Material& m = scene_.MaterialOf(el.polygon);
    const glm::vec3 b = m.emission + m.reflectance * h;
    const double delta = static_cast<double>(MaxChannel(glm::abs(b - state_.element_radiosity[e])));
    const double area = static_cast<double>(hierarchy_.Area(e));
    change.largest = std::max(change.largest, delta);
    change.power += area * delta;
    change.total_power += area * static_cast<double>(MaxChannel(b));
    state_.element_radiosity[e] = b;
    state_.element_irradiance[e] = h;  // a leaf keeps its total (see RadiosityState)
    return scale * b;  // what its ancestors emit for it
  }
  const uint32_t first = el.first_child;
  glm::vec3 sum(0.f);
  float area = 0.f;
  for (uint32_t k = 0; k < 4; ++k) {
    const float a = hierarchy_.Area(first + k);
    sum += a * PushPullElement(first + k, from_clusters, from_elements + state_.element_irradiance[e], change);
    area += a;
  }
  const glm::vec3 b = area > 0.f ? sum / area : glm::vec3(0.f);
  state_.element_radiosity[e] = b;
  return b;
}

glm::vec3 HrcSolver::PushPullNode(NodeId node, std::vector<DirectionalIrradiance>& dirs, LeafChange& change) {
  if (!node.is_cluster()) {
    // An input polygon: turn the clusters' directional irradiance into its own.
    const glm::vec3 n = hierarchy_.Normal(node.index());
    return PushPullElement(node.index(), IrradianceOn(n, dirs), glm::vec3(0.f), change);
  }
  const uint32_t c = node.index();
  const size_t mark = dirs.size();
  for (uint32_t i = state_.cluster_first[c]; i < state_.cluster_first[c + 1]; ++i)
    dirs.push_back(state_.cluster_irradiance[i]);
  const ClusterNode& cl = hierarchy_.cluster(c);
  glm::vec3 sum(0.f);
  for (NodeId child : hierarchy_.children(cl)) sum += hierarchy_.NodeArea(child) * PushPullNode(child, dirs, change);
  dirs.resize(mark);
  const glm::vec3 b = cl.area > 0.f ? sum / cl.area : glm::vec3(0.f);
  state_.cluster_radiosity[c] = b;
  return b;
}

LeafChange HrcSolver::PushPull() {
  std::vector<DirectionalIrradiance> dirs;
  LeafChange change;
  PushPullNode(hierarchy_.root(), dirs, change);
  return change;
}

std::vector<float> HrcSolver::CoefficientSums() {
  std::vector<float> sums = UnitSums();
  if (!leaf_scale_.empty())
    for (uint32_t e = 0; e < sums.size(); ++e) sums[e] *= leaf_scale_[e];
  return sums;
}

void HrcSolver::Pull() {
  // A push-pull with nothing gathered and emission-only leaves.
  element_link_first_.clear();
  state_.cluster_first.assign(hierarchy_.cluster_count() + 1, 0);
  state_.cluster_irradiance.clear();
  PushPull();
}

Status HrcSolver::Run(SolveStats& stats, const SolveCallbacks& callbacks, Checkpointer* checkpointer) {
  const auto start = std::chrono::steady_clock::now();
  const double elapsed_before = run_.elapsed_s;
  while (!run_.finished && run_.iterations < options_.max_iterations) {
    const int it = run_.iterations + 1;
    const size_t links_before = links_.size();
    const uint64_t refined = Refine();
    if (options_.level_sums && (it == 1 || refined > 0)) LevelSums();
    Gather();
    if (options_.leaf_correction && (it == 1 || refined > 0))
      ComputeLeafCorrections(hierarchy_, transfer_, links_, {element_link_first_, element_link_arrivals_}, *pool_,
                             state_.element_correction);
    // What the links gather from: the radiosity of the last push-pull (the
    // emission alone before the first).
    const glm::dvec3 sent = static_cast<double>(hierarchy_.cluster(0).area) * glm::dvec3(state_.cluster_radiosity[0]);
    const LeafChange change = PushPull();
    if (options_.conserve_delivery) delivery_scale_ = DeliveryScale(sent, change.delivered);
    least_delivery_scale_ =
        std::min(least_delivery_scale_, std::min({delivery_scale_.x, delivery_scale_.y, delivery_scale_.z}));
    // The power of the change still to come, relative to the leaves' (see
    // RemainingChange), once refinement has settled.
    const double remaining = RemainingChange(run_, change.power);
    NoteRunaway(run_, change.total_power, bound_power_);
    const double residual = change.total_power > 0.0 ? std::max(change.power, remaining) / change.total_power : 0.0;
    const bool refinement_settled = refined <= links_before / 1000;
    run_.iterations = it;
    run_.residual = residual;
    run_.converged = it > 1 && refinement_settled && residual < options_.tolerance;
    run_.finished = run_.converged || it >= options_.max_iterations || Diverging(run_);
    run_.elapsed_s = elapsed_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (checkpointer) {
      const uint64_t expected = links_bytes() + hierarchy_.element_bytes() + state_.element_bytes();
      HRAD_RETURN_IF_ERROR(
          checkpointer->AfterIteration(run_, expected, [this](ByteSink& sink) { return SaveState(sink); }));
    }
    if (callbacks.on_iteration) {
      IterationReport r = MakeIterationReport(run_, links_.size(), rays_, checkpointer);
      r.links_refined = refined;
      callbacks.on_iteration(r);
    }
  }
  stats.iterations = run_.iterations;
  stats.residual = run_.residual;
  stats.converged = run_.converged != 0;
  stats.diverged = Diverging(run_);
  stats.least_delivery_scale = static_cast<double>(least_delivery_scale_);
  stats.rays = rays_;
  stats.mem_refine_peak_bytes = refine_peak_bytes_;
  stats.links = links_.size();
  stats.elements = hierarchy_.element_count();
  stats.epsilon = options_.epsilon;
  return Status::Ok();
}

}  // namespace hrad
