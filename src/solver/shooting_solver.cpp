#include "solver/shooting_solver.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <string>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "solver/link_cost.h"
#include "solver/solver_common.h"
#include "util/check.h"
#include "util/pool_growth.h"

namespace hrad {

ShootingSolver::ShootingSolver(const Scene& scene, const Visibility& visibility, const SolverOptions& options)
    : scene_(scene),
      options_(options),
      // In core the polygons' normals come from a table (12 bytes a polygon;
      // the corners' Newell sum was 4% of SH's shooting solve); under a
      // budget those bytes go to links and textures instead.
      hierarchy_(scene, HierarchyOptions{.seed = options.seed, .cached_normals = options.memory_budget_bytes == 0}),
      transfer_(hierarchy_, &visibility, MakeTransferOptions(options)),
      textures_(hierarchy_),
      cache_(options.memory_budget_bytes > 0 ? 0 : size_t{1} << 20) {
  if (options.threads > 0) own_pool_ = std::make_unique<ThreadPool>(options.threads);
  pool_ = own_pool_ ? own_pool_.get() : &ThreadPool::Default();
  emitted_power_ = EmittedPower(scene);
  epsilon_watts_ = options.epsilon * emitted_power_;
  bound_power_ = EnergyBoundPower(scene);
  shot_last_ = emitted_power_;
  floor_ = ElementFloor(options, visibility.offset());
  const size_t n = hierarchy_.element_count();
  polygons_ = static_cast<uint32_t>(n);
  // Unshot = radiosity = emission at the polygons (the texture roots as
  // built), pulled up the clusters.
  const size_t nc = hierarchy_.cluster_count();
  cluster_u_.assign(nc, glm::vec3(0.f));
  PullUnshot();
  // A cluster's radiosity is read only where it is simplified (its output):
  // without a view it is not kept (12 bytes a cluster).
  if (options.simplify_view) cluster_b_ = cluster_u_, simplified_next_u_.assign(nc, glm::vec3(0.f));
  self_transfer_.assign(nc, SelfTransfer{});
  if (options.simplify_view) simplified_.assign(nc, 0);
  // Under a budget the polygons' normals are not kept, and drawing a
  // cluster's samples again for every link with a cluster end was 9% of a
  // hall's solve: each thread keeps its last clusters' (ClusterSampleCache),
  // the slots shared out among the threads, so that their bytes (counted
  // with the clusters, at most a 64th of the budget) do not depend on the
  // thread count.
  if (options.memory_budget_bytes > 0) {
    sample_cache_slots_ = ClusterSampleCache::TotalSlots(nc, options.memory_budget_bytes);
    transfer_.UseSampleCache(sample_cache_slots_ / pool_->thread_count());
  }
  // A slot a cluster in core; under a budget, a 64th of it.
  exposed_.Reset(nc, options.memory_budget_bytes > 0 ? ExposedUnshot::SlotsFor(nc, options.memory_budget_bytes) : 0);
  // The budget caps everything resident but the visibility structure: what
  // the clusters and the scene's materials take (fixed for the solve) is
  // taken off it first, and the pools' decisions see the rest. A budget
  // below the fixed part leaves a byte, so that Solve() refuses it.
  fixed_bytes_ = FixedBytes();
  if (options.memory_budget_bytes > 0) {
    budget_bytes_ = options.memory_budget_bytes > fixed_bytes_ ? options.memory_budget_bytes - fixed_bytes_ : 1;
    // The link branches' log takes its share off the pools whether or not
    // pages are attached: the same decisions with and without a store.
    if (options.page_branches) {
      paging_reserve_bytes_ = TransferPages::ReservedBytes(budget_bytes_);
      budget_bytes_ = std::max<size_t>(1, budget_bytes_ - paging_reserve_bytes_);
    }
    cache_ = TransferCache(budget_bytes_ / 8 / TransferCache::kSlotBytes);
  }
  HierLink root;
  root.receiver = root.emitter = hierarchy_.root();
  root.set_must_refine(true);  // its coefficient is known once its children were seen
  root_link_ = NewLink(root);
}

// ---- nodes -----------------------------------------------------------------

bool ShootingSolver::IsSource(NodeId node) const {
  return !node.is_cluster() && scene_.MaterialOf(hierarchy_.element(node.index()).polygon).IsEmitter();
}

void ShootingSolver::Reference(NodeId node, int change) {
  if (node.is_cluster() || node.index() < polygons_) return;  // input polygons are never collapsed
  refs_[node.index() - polygons_] += static_cast<uint32_t>(change);
}

glm::vec3 ShootingSolver::Unshot(NodeId node) const {
  return node.is_cluster() ? cluster_u_[node.index()] : textures_.unshot(TextureOf(node.index()));
}

bool ShootingSolver::Splittable(NodeId node, uint32_t common) const {
  if (node.is_cluster()) return hierarchy_.cluster(node.index()).child_count > 0 && !IsSimplified(node.index());
  const uint32_t e = node.index();
  if (!hierarchy_.IsLeaf(e)) return true;
  if (!floor_.AllowsSplit(hierarchy_, e, common)) return false;
  // The budget holds the hierarchy too: no new elements or texture nodes
  // past it. Measured on the live links, as the creation criterion: the
  // link pool's capacity keeps the high-water mark of the links used on
  // the fly, and measured on it no element was ever made again after the
  // second iteration (SH at 16 MiB: 11.6% of the light lost, against 6%).
  // The pools grow by an eighth: a split that makes one grow adds that step.
  // The link pool's free slots (links used on the fly and freed) count as
  // room up to a twentieth of the budget: past that the pool's capacity
  // and the hierarchy together would overrun it. In the first shot, before
  // any links used on the fly were measured, the least reserve for them
  // (a tenth) is left: the Cornell box at 200 KB subdivided to 90% of its
  // budget in the first shot and reached 1.105x in the second. Leaving the
  // whole measured reserve (OnTheFlyReserve) in every shot starved SH at
  // 8 MiB instead (RMS 0.439 -> 0.479).
  const size_t budget = budget_bytes_;
  const size_t resident = ResidentBytes();
  const size_t reserve = iteration_ <= 1 ? budget / 10 : 0;
  if (budget > 0 && std::max(LiveBytes() + reserve, resident > budget / 20 ? resident - budget / 20 : 0) +
                            SubdivisionGrowthBytes(e) + 4 * (kElementBytes + RadiosityTextures::kBytesPerNode) >
                        budget)
    return false;
  return true;
}

size_t ShootingSolver::SubdivisionGrowthBytes(uint32_t e) const {
  size_t own = 0;
  const size_t n = hierarchy_.element_count() - polygons_ + 4;
  if (n > element_texture_.capacity()) own = (GrownCapacity(n) - element_texture_.capacity()) * 2 * sizeof(uint32_t);
  return hierarchy_.SubdivideGrowthBytes() + (texture_pager_ ? 0 : textures_.SplitGrowthBytes(TextureOf(e).chunk)) + own;
}

void ShootingSolver::ChildrenOf(NodeId node, std::vector<NodeId>& kids) {
  kids.clear();
  if (node.is_cluster()) {
    auto c = hierarchy_.children(hierarchy_.cluster(node.index()));
    kids.assign(c.begin(), c.end());
    return;
  }
  const uint32_t e = node.index();
  uint32_t first = hierarchy_.element(e).first_child;
  if (first == kNoChild) {
    first = hierarchy_.Subdivide(e);
    if (element_texture_.size() < hierarchy_.element_count() - polygons_) {
      const size_t n = hierarchy_.element_count() - polygons_;
      if (n > element_texture_.capacity()) {  // by an eighth, as the pools
        element_texture_.reserve(GrownCapacity(n));
        refs_.reserve(GrownCapacity(n));
      }
      element_texture_.resize(hierarchy_.element_count() - polygons_);
      refs_.resize(hierarchy_.element_count() - polygons_, 0);
    }
    // The texture always contains the element subtree: split it where the
    // elements now go deeper than it ever did.
    const TexelId t = TextureOf(e);
    if (textures_.IsLeaf(t)) {
      std::array<float, 4> areas;
      for (uint32_t k = 0; k < 4; ++k) areas[k] = hierarchy_.Area(first + k);
      textures_.Split(t, areas);
    }
    const uint32_t tc = textures_.first_child(t);
    for (uint32_t k = 0; k < 4; ++k) {
      element_texture_[first + k - polygons_] = tc + k;
      HRAD_CHECK(refs_[first + k - polygons_] == 0);
    }
    NoteResident();
  }
  for (uint32_t k = 0; k < 4; ++k) kids.push_back(NodeId::Element(first + k));
}

// ---- links -----------------------------------------------------------------

uint32_t ShootingSolver::NewLink(const HierLink& link) {
  const uint32_t id = links_.Allocate(link);
  if (visit_.size() < links_.slot_count()) {
    if (visit_.capacity() < links_.capacity()) {
      visit_.reserve(links_.capacity()), kept_.reserve(links_.capacity()), cost_.reserve(links_.capacity());
      emitter_seen_.reserve(links_.capacity());
    }
    visit_.resize(links_.slot_count(), kNotVisited);
    kept_.resize(links_.slot_count(), 0);
    cost_.resize(links_.slot_count(), 0);
    emitter_seen_.resize(links_.slot_count(), 0);
  }
  visit_[id] = kNotVisited;
  kept_[id] = 0;
  cost_[id] = 0;
  emitter_seen_[id] = 0;
  live_peak_ = std::max(live_peak_, links_.live());
  Reference(link.receiver, +1);
  if (link.emitter != link.receiver) Reference(link.emitter, +1);
  NoteResident();
  return id;
}

void ShootingSolver::FreeChildren(uint32_t id) {
  uint32_t c = links_[id].first_child;
  links_[id].first_child = kNoLink;
  while (c != kNoLink) {
    const uint32_t next = links_[c].next_sibling();
    FreeLink(c);
    c = next;
  }
}

void ShootingSolver::FreeLink(uint32_t id) {
  FreeChildren(id);
  const HierLink& l = links_[id];
  Reference(l.receiver, -1);
  if (l.emitter != l.receiver) Reference(l.emitter, -1);
  links_.Free(id);
}

ShootingSolver::Step ShootingSolver::StoredSplit(const HierLink& l, Step decided) const {
  if (l.is_self()) return Step::kSplitSelf;
  if (l.first_child == kNoLink) return decided;
  return links_[l.first_child].receiver == l.receiver ? Step::kSplitEmitter : Step::kSplitReceiver;
}

void ShootingSolver::Expand(uint32_t id, Step step, double epsilon_watts, std::vector<std::pair<uint32_t, int>>& out,
                            std::vector<uint32_t>& fresh) {
  out.clear();
  const NodeId r = links_[id].receiver, s = links_[id].emitter;
  std::vector<NodeId> kids_r, kids_s;
  // The pairs the split makes, each with its receiver's index among r's children.
  std::vector<std::pair<HierLink, int>> pairs;
  // Two surfaces that face away from each other (the children of a split
  // that lie behind the other end, or coplanar polygons of a floor) make no
  // link: their coefficient is exactly 0 (TransferEvaluator::FacesAway),
  // gathered as nothing and never stored, and on halls most of a split's
  // pairs are such (MH under a budget: 69% of the evaluations cost
  // nothing), each costing a link made, looked up, decided and freed.
  auto pair = [&](NodeId a, NodeId b, int index) {
    if (!a.is_cluster() && !b.is_cluster() && transfer_.FacesAway(a.index(), b.index())) return;
    HierLink l;
    l.receiver = a, l.emitter = b;
    pairs.push_back({l, index});
  };
  switch (step) {
    case Step::kSplitReceiver:
      ChildrenOf(r, kids_r);
      for (size_t k = 0; k < kids_r.size(); ++k) pair(kids_r[k], s, static_cast<int>(k));
      break;
    case Step::kSplitEmitter:
      ChildrenOf(s, kids_s);
      for (NodeId k : kids_s) pair(r, k, -1);
      break;
    case Step::kSplitSelf:
      ChildrenOf(r, kids_r);
      for (size_t i = 0; i < kids_r.size(); ++i)
        for (size_t j = 0; j < kids_r.size(); ++j)
          if (i != j || kids_r[i].is_cluster()) pair(kids_r[i], kids_r[j], static_cast<int>(i));  // a flat surface does not light itself
      break;
    case Step::kGather:
      HRAD_CHECK(false);
  }
  // Stored children are reused (their coefficients and visibility cost
  // rays); missing ones, e.g. links from a source that were not stored,
  // are made again.
  std::vector<uint32_t> stored;
  for (uint32_t c = links_[id].first_child; c != kNoLink; c = links_[c].next_sibling()) stored.push_back(c);
  std::vector<uint32_t> ids;
  ids.reserve(pairs.size());
  // A receiver split's children share the parent's emitter: its unshot
  // radiosity read once (it may be paged).
  const float parent_unshot = step == Step::kSplitReceiver ? MaxChannel(Unshot(s)) : 0.f;
  for (auto& [l, index] : pairs) {
    uint32_t found = kNoLink;
    for (uint32_t& c : stored) {
      if (c != kNoLink && links_[c].receiver == l.receiver && links_[c].emitter == l.emitter) {
        found = c;
        c = kNoLink;
        break;
      }
    }
    if (found == kNoLink) {
      if (l.is_self()) {
        // Its transfer as last measured (a simplified cluster's: its
        // contents' mutual light before they went); refined blind only the
        // first time.
        const SelfTransfer& t = self_transfer_[l.receiver.index()];
        if (t.unoccluded >= 0.f) {
          l.unoccluded = t.unoccluded;
          l.visibility = t.visibility;
        } else {
          l.set_must_refine(true);
        }
      }
      found = NewLink(l);
      if (!l.is_self()) {
        fresh.push_back(found);
        fresh_power_.push_back(
            {step == Step::kSplitReceiver ? CarriedPower(l, parent_unshot) : CarriedPower(l), epsilon_watts});
      }
    }
    ids.push_back(found);
    out.push_back({found, index});
  }
  for (uint32_t c : stored)
    if (c != kNoLink) FreeLink(c);  // a split made another way before
  for (size_t k = 0; k < ids.size(); ++k) links_[ids[k]].set_next_sibling(k + 1 < ids.size() ? ids[k + 1] : kNoLink);
  links_[id].first_child = ids.empty() ? kNoLink : ids[0];
}

void ShootingSolver::GatherLink(uint32_t id, Gathered& g) {
  const HierLink& l = links_[id];
  const float k = l.coefficient();
  if (!(k > 0.f)) return;
  if (l.is_self()) {
    g.uniform += k * cluster_u_[l.receiver.index()];
    return;
  }
  // A cluster sends its mean scaled to the parts of it that the link's rays
  // saw (solver/exposed_unshot.h); the roots' values never leave memory.
  const RadiosityTextures& textures = textures_;
  const float exposed = l.emitter.is_cluster() ? exposed_.Ratio(hierarchy_, l.emitter.index(), emitter_seen_[id],
                                                                [&](uint32_t polygon) {
                                                                  return textures.unshot(RadiosityTextures::Root(polygon));
                                                                })
                                               : 1.f;
  const glm::vec3 h = k * exposed * Unshot(l.emitter);
  if (!l.receiver.is_cluster()) {
    g.h += h;
    return;
  }
  if (l.overlap_measured()) {
    // No direction between overlapping ends: the power that the link
    // carries, A'_R k U, spread over the cluster's surfaces alike.
    const float area = hierarchy_.NodeArea(l.receiver);
    g.uniform += (area > 0.f ? EffectiveArea(hierarchy_, l.receiver, l.emitter) / area : 0.f) * h;
    return;
  }
  const glm::vec3 d = hierarchy_.Center(l.emitter) - hierarchy_.Center(l.receiver);
  const float len = glm::length(d);
  g.dirs.push_back({len > 0.f ? d / len : glm::vec3(0.f), h});
}

void ShootingSolver::Arrive(NodeId receiver, std::vector<Item>& work, std::vector<std::vector<Item>>& down,
                            Gathered& g) {
  std::vector<uint32_t> fresh;
  std::vector<std::pair<uint32_t, int>> kids;
  size_t begin = 0;
  while (begin < work.size()) {
    const size_t end = work.size();
    for (size_t i = begin; i < end; ++i) {
      const Item item = work[i];
      const HierLink link = links_[item.link];  // a copy: Expand below changes the pool
      HRAD_CHECK(link.receiver == receiver);
      if (item.depth >= demand_.size()) demand_.resize(item.depth + 1, 0);
      if (!IsEmpty(link) && (iteration_ == 1 || !IsSource(link.emitter))) ++demand_[item.depth];
      // Nothing to shoot from the emitter (a dark part of the scene in the
      // first shots): no transfer, and no reason to refine or to drop what
      // is stored below the link.
      if (Unshot(link.emitter) == glm::vec3(0.f)) {
        visit_[item.link] = kSkipped;
        continue;
      }
      double epsilon_watts = 0.0;
      const Step decided = Decide(link, &epsilon_watts);
      if (decided == Step::kGather) {
        // Link removal: a stored refinement this link no longer needs.
        if (link.first_child != kNoLink) FreeChildren(item.link);
        // It wanted refinement, but neither end can split: its rays now.
        if (Deferred(links_[item.link].visibility)) {
          uint32_t n = 0;
          ResolveVisibility(item.link, &n);
          rays_ += n;
        }
        GatherLink(item.link, g);
        if (link.overlap_measured()) ++overlap_gathers_;
        visit_[item.link] = kGathered;
        continue;
      }
      visit_[item.link] = kRefined;
      Expand(item.link, StoredSplit(link, decided), epsilon_watts, kids, fresh);
      for (const auto& [child, index] : kids) {
        if (index < 0) {
          work.push_back({child, item.depth + 1});
        } else {
          HRAD_CHECK(static_cast<size_t>(index) < down.size());  // a simplified cluster is never split
          down[static_cast<size_t>(index)].push_back({child, item.depth + 1});
        }
      }
    }
    EvaluateFresh(fresh);  // before the new links are decided, here or below
    begin = end;
  }
}

bool ShootingSolver::Creatable(const HierLink& l, uint32_t depth) const {
  if (iteration_ == 1) return false;  // every transfer of the first shot is from a source
  if (IsEmpty(l) || IsSource(l.emitter)) return false;
  if (depth > cutoff_) return false;
  // Live links, not the pool's capacity: a capacity grown by the links used
  // on the fly stays after they are freed, and its free slots are reused.
  // What is stored must leave the room that the links used on the fly
  // took last time.
  return budget_bytes_ == 0 || LiveBytes() + OnTheFlyReserve() <= budget_bytes_;
}

void ShootingSolver::Finalize(const std::vector<Item>& work) {
  for (size_t i = work.size(); i-- > 0;) {
    const uint32_t id = work[i].link;
    bool keep = false;
    if (visit_[id] == kRefined) {
      HierLink& l = links_[id];
      // The coefficient from the children (section 4.3): a split receiver
      // averages its children's by effective area, a split emitter sums
      // them, a self-link sums its children's power over the cluster's area.
      double unocc = 0.0, coef = 0.0;
      bool any_kept = false, any_unknown = false;
      uint64_t subtree_cost = 0;  // its children's (not its own, which a stored link keeps from long ago)
      bool same_emitter = true;
      uint8_t seen = 0;
      for (uint32_t c = l.first_child; c != kNoLink; c = links_[c].next_sibling()) {
        const HierLink& k = links_[c];
        double w = 1.0;
        if (l.is_self()) {
          w = static_cast<double>((k.is_self() ? hierarchy_.NodeArea(k.receiver) : EffectiveArea(hierarchy_, k.receiver, k.emitter)) /
                                  hierarchy_.NodeArea(l.receiver));
        } else if (k.receiver != l.receiver) {
          const float parent = EffectiveArea(hierarchy_, l.receiver, l.emitter);
          w = parent > 0.f ? static_cast<double>(EffectiveArea(hierarchy_, k.receiver, k.emitter) / parent) : 0.0;
        }
        unocc += w * static_cast<double>(k.unoccluded);
        coef += w * static_cast<double>(k.coefficient());
        any_kept = any_kept || kept_[c] != 0;
        any_unknown = any_unknown || k.must_refine();
        subtree_cost += DecodeCost(cost_[c]);
        same_emitter = same_emitter && k.emitter == l.emitter;
        seen |= emitter_seen_[c];
      }
      cost_[id] = EncodeCost(subtree_cost);
      // Gathered itself later, the link sends from what its children saw
      // of the same emitter; split at the emitter, its mean (no mask).
      emitter_seen_[id] = same_emitter ? seen : 0;
      l.unoccluded = static_cast<float>(unocc);
      l.visibility = unocc > 0.0 ? static_cast<float>(std::min(1.0, coef / unocc)) : 1.f;
      if (l.is_self()) {
        l.set_must_refine(false);
        self_transfer_[l.receiver.index()] = {l.unoccluded, l.visibility};
      } else if (l.must_refine() && !any_unknown) {
        // Measured: from now on the link is refined by its power alone.
        l.set_must_refine(false);
        l.set_overlap_measured(true);
      }
      if (any_kept) {
        // Passive: its children stay, with the siblings of a kept one kept
        // for consistency, but for empty ones and links from sources (made
        // again when the link is next refined).
        std::vector<uint32_t> stay;
        for (uint32_t c = l.first_child; c != kNoLink;) {
          const uint32_t next = links_[c].next_sibling();
          if (!kept_[c] && (IsEmpty(links_[c]) || IsSource(links_[c].emitter))) {
            links_[c].set_next_sibling(kNoLink);
            FreeLink(c);
          } else {
            stay.push_back(c);
          }
          c = next;
        }
        for (size_t k = 0; k < stay.size(); ++k)
          links_[stay[k]].set_next_sibling(k + 1 < stay.size() ? stay[k + 1] : kNoLink);
        links_[id].first_child = stay.empty() ? kNoLink : stay[0];
        keep = true;
      } else {
        FreeChildren(id);
        keep = Creatable(links_[id], work[i].depth);
      }
    } else if (visit_[id] == kSkipped && links_[id].first_child != kNoLink) {
      keep = true;  // passive and left as it was
    } else {
      keep = Creatable(links_[id], work[i].depth);
    }
    if (id == root_link_) keep = true;
    // A measured overlap that is not stored is remembered in the cache if
    // the next shot will gather it (its power falls by the shots' ratio):
    // found there, it saves refining its whole subtree blind again. One
    // that will be refined anyway would only push out its children.
    if (!keep && visit_[id] == kRefined && links_[id].overlap_measured() &&
        CarriedPower(links_[id]) * static_cast<double>(links_[id].unoccluded) * ShotRatio() <=
            EpsilonWatts(links_[id].receiver, links_[id].emitter)) {
      const HierLink& l = links_[id];
      cache_.Store(NodeKey(l.receiver), NodeKey(l.emitter), {l.unoccluded, l.visibility, false, true, 0, emitter_seen_[id]},
                   DecodeCost(cost_[id]));
    }
    visit_[id] = kNotVisited;
    kept_[id] = keep ? 1 : 0;
  }
}

// ---- the traversal -----------------------------------------------------------

void ShootingSolver::ShootCluster(uint32_t c, std::vector<Item>& work, std::vector<DirectionalIrradiance>& dirs,
                                  glm::vec3 uniform) {
  if (IsSimplified(c)) return ShootSimplified(c, work, dirs, uniform);
  EnterPosition();
  const ClusterNode& cl = hierarchy_.cluster(c);
  const std::span<const NodeId> kids = hierarchy_.children(cl);
  std::vector<std::vector<Item>> down(kids.size());
  Gathered g;
  Arrive(NodeId::Cluster(c), work, down, g);
  const size_t mark = dirs.size();
  dirs.insert(dirs.end(), g.dirs.begin(), g.dirs.end());
  uniform += g.uniform;
  glm::vec3 b(0.f);
  for (size_t k = 0; k < kids.size(); ++k) {
    const NodeId child = kids[k];
    const float area = hierarchy_.NodeArea(child);
    if (child.is_cluster()) {
      ShootCluster(child.index(), down[k], dirs, uniform);
      if (!cluster_b_.empty()) b += area * cluster_b_[child.index()];
      continue;
    }
    // An input polygon: the clusters' directional irradiance by its own cosine.
    const glm::vec3 n = hierarchy_.Normal(child.index());
    ShootElement(child.index(), down[k], IrradianceOn(n, dirs, uniform));
    if (!cluster_b_.empty()) b += area * textures_.radiosity(RadiosityTextures::Root(child.index()));
  }
  dirs.resize(mark);
  if (!cluster_b_.empty()) cluster_b_[c] = cl.area > 0.f ? b / cl.area : glm::vec3(0.f);
  Finalize(work);
}

bool ShootingSolver::ShootElement(uint32_t e, std::vector<Item>& work, glm::vec3 inherited) {
  if (e < polygons_) EnterPosition();  // its elements share its position
  std::vector<std::vector<Item>> down(4);
  Gathered g;
  Arrive(NodeId::Element(e), work, down, g);
  const glm::vec3 h = inherited + g.h;
  const TexelId t = TextureOf(e);
  bool referenced = false;
  if (hierarchy_.IsLeaf(e)) {
    // Reflect: the whole texture below the leaf gains the same radiosity.
    delivered_power_ += static_cast<double>(hierarchy_.Area(e)) * glm::dvec3(h);
    const glm::vec3 delta = scene_.MaterialOf(hierarchy_.element(e).polygon).reflectance * (delivery_.scale * h);
    textures_.Reflect(t, delta);
    max_delta_ = std::max(max_delta_, static_cast<double>(MaxChannel(delta)));
    reflected_power_ += static_cast<double>(hierarchy_.Area(e) * MaxChannel(delta));
  } else {
    const uint32_t first = hierarchy_.element(e).first_child;
    glm::vec3 b(0.f), u(0.f);
    float area = 0.f;
    for (uint32_t k = 0; k < 4; ++k) {
      referenced = ShootElement(first + k, down[k], h) || referenced;
      const TexelId tk = TextureOf(first + k);
      b += textures_.area(tk) * textures_.radiosity(tk);
      u += textures_.area(tk) * textures_.next_unshot(tk);
      area += textures_.area(tk);
    }
    if (area > 0.f) textures_.radiosity(t) = b / area, textures_.next_unshot(t) = u / area;
    // Texture replacement: nothing refers to the subdivision any more.
    if (!referenced && options_.texture_replacement) hierarchy_.Collapse(e);
  }
  Finalize(work);
  return referenced || Referenced(e);
}

void ShootingSolver::ShootSimplified(uint32_t c, std::vector<Item>& work,
                                     const std::vector<DirectionalIrradiance>& dirs, glm::vec3 uniform) {
  EnterPosition();
  std::vector<std::vector<Item>> down;  // no receiver splits: the cluster is a leaf
  Gathered g;
  Arrive(NodeId::Cluster(c), work, down, g);
  // A volumetric element: from direction w it receives over its projected
  // area towards w (Hierarchy::ProjectedArea, as the links' reciprocity
  // counts it), so its surfaces' mean irradiance is that area over its
  // own times the irradiance of a surface facing the emitter.
  const NodeId node = NodeId::Cluster(c);
  const float area = hierarchy_.NodeArea(node);
  auto facing = [&](const glm::vec3& w) {
    return w != glm::vec3(0.f) && area > 0.f ? hierarchy_.ProjectedArea(c, w) / area : 0.25f;
  };
  glm::vec3 h = uniform + g.uniform;
  for (const DirectionalIrradiance& d : dirs) h += facing(d.direction) * d.irradiance;
  for (const DirectionalIrradiance& d : g.dirs) h += facing(d.direction) * d.irradiance;
  delivered_power_ += static_cast<double>(hierarchy_.NodeArea(node)) * glm::dvec3(h);
  const glm::vec3 delta = hierarchy_.Reflectance(node) * (delivery_.scale * h);
  cluster_b_[c] += delta;
  simplified_next_u_[c] = delta;
  max_delta_ = std::max(max_delta_, static_cast<double>(MaxChannel(delta)));
  reflected_power_ += static_cast<double>(hierarchy_.NodeArea(node) * MaxChannel(delta));
  Finalize(work);
}

void ShootingSolver::PullUnshot() {
  const RadiosityTextures& textures = textures_;  // the roots' values, without their chunks
  for (size_t c = cluster_u_.size(); c-- > 0;) {  // pre-order ids: children after their parent
    // Simplified after the second shot (SimplifyClusters), a cluster is
    // shot as one element from the third on: then what it gathered is its own.
    if (iteration_ > 2 && IsSimplified(static_cast<uint32_t>(c))) {
      cluster_u_[c] = simplified_next_u_[c];
      continue;
    }
    const ClusterNode& cl = hierarchy_.cluster(static_cast<uint32_t>(c));
    glm::vec3 sum(0.f);
    for (NodeId k : hierarchy_.children(cl))
      sum += hierarchy_.NodeArea(k) *
             (k.is_cluster() ? cluster_u_[k.index()] : textures.unshot(RadiosityTextures::Root(k.index())));
    cluster_u_[c] = cl.area > 0.f ? sum / cl.area : glm::vec3(0.f);
  }
}

bool ShootingSolver::CollapseUnreferenced(uint32_t e) {
  bool referenced = Referenced(e);
  const uint32_t first = hierarchy_.element(e).first_child;
  if (first == kNoChild) return referenced;
  bool below = false;
  for (uint32_t k = 0; k < 4; ++k) below = CollapseUnreferenced(first + k) || below;
  if (!below) hierarchy_.Collapse(e);
  return referenced || below;
}

double ShootingSolver::Iterate() {
  ++iteration_;
  // The power still to come through a link is this shot's times the
  // geometric series of the shots' ratio, 1 / (1 - ratio) (see Decide()).
  // Sources shoot once (the first iteration).
  if (iteration_ >= 2) {
    shot_before_ = shot_last_;
    shot_last_ = reflected_power_;
    const double ratio = shot_before_ > 0.0 ? shot_last_ / shot_before_ : 0.0;
    shot_ratio_ = std::clamp(ratio, 0.0, 0.9);
    to_come_ = 1.0 / (1.0 - shot_ratio_);
  }
  max_delta_ = 0.0;
  reflected_power_ = 0.0;
  exposed_.NewShot();
  last_demand_ = std::move(demand_);
  live_peak_ = links_.live();
  demand_.clear();
  EstimateCutoff();
  min_cutoff_ = std::min(min_cutoff_, cutoff_);
  root_unshot_power_ = static_cast<double>(hierarchy_.cluster(0).area * MaxChannel(cluster_u_[0]));
  const glm::dvec3 sent = static_cast<double>(hierarchy_.cluster(0).area) * glm::dvec3(cluster_u_[0]);
  delivered_power_ = glm::dvec3(0.0);
  if (options_.conserve_delivery) delivery_.Begin(sent);
  std::vector<Item> work{{root_link_, 0}};
  std::vector<DirectionalIrradiance> dirs;
  position_ = 0;
  if (pages_) pages_->BeginShot();
  ShootCluster(0, work, dirs, glm::vec3(0.f));
  if (options_.conserve_delivery) delivery_.End(sent, delivered_power_);
  // Cluster simplification once the direct light and its first bounce were
  // shot at full resolution (and every cluster's self-link refined once).
  if (iteration_ == 2 && options_.simplify_view) SimplifyClusters();
  if (texture_pager_) texture_pager_->Balance();
  // Subdivisions made only to emit from (after their polygon was walked).
  if (options_.texture_replacement)
    for (uint32_t p = 0; p < scene_.polygon_count(); ++p) CollapseUnreferenced(p);
  textures_.SwapUnshot();
  PullUnshot();
  transient_links_ = live_peak_ - links_.live();
  NoteResident();
  return max_delta_;
}

Status ShootingSolver::Run(SolveStats& stats, const SolveCallbacks& callbacks, Checkpointer* checkpointer) {
  const auto start = std::chrono::steady_clock::now();
  const double elapsed_before = run_.elapsed_s;
  // Stopping test on power, not on the largest change: the first shots are
  // concentrated (the largest change falls fast from the direct light's
  // peak while much power is still unshot) and a ratio of largest changes
  // stopped the Cornell box with 5% of its light missing. Each shot is the
  // previous one reflected once more, so the power still to come is the
  // last shot's extrapolated as a geometric series.
  if (run_.iterations == 0) run_.total = emitted_power_;
  // A radiosity texture chunk that cannot be read back ends the solve.
  try {
    while (!run_.finished && run_.iterations < options_.max_iterations) {
      Iterate();
      if (pages_) pages_->Commit();  // before a checkpoint: one write transaction at a time
      const int it = ++run_.iterations;
      const double shot = reflected_power_;
      run_.total += shot;
      const double remaining = RemainingChange(run_, shot);
      NoteRunaway(run_, run_.total, bound_power_);  // the total shot is the light held
      const double residual = run_.total > 0.0 ? std::max(shot, remaining) / run_.total : 0.0;
      run_.residual = residual;
      run_.converged = it > 1 && residual < options_.tolerance;
      run_.finished = run_.converged || it >= options_.max_iterations || Diverging(run_);
      run_.elapsed_s = elapsed_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (checkpointer) {
        HRAD_RETURN_IF_ERROR(checkpointer->AfterIteration(run_, ResidentBytes() + LiveBytes(),
                                                          [this](ByteSink& sink) { return SaveState(sink); }));
      }
      if (callbacks.on_iteration) {
        IterationReport r = MakeIterationReport(run_, links_.live(), rays_, checkpointer);
        r.resident_bytes = ResidentBytes();
        // The radiosity textures' store counts with the checkpoints' (as in
        // SolveStats): every page that went out or came back.
        if (texture_pager_) {
          const storage::StorageStats& t = texture_pager_->store_stats();
          r.store_pages_written += t.pages_written;
          r.store_pages_read += t.pages_read;
          r.store_raw_bytes_written += t.raw_bytes_written;
          r.store_stored_bytes_written += t.stored_bytes_written;
          r.store_io_s += t.io_seconds;
        }
        if (pages_) {  // and the link branches' log
          const storage::StorageStats t = pages_->storage_stats();
          r.store_pages_written += t.pages_written;
          r.store_pages_read += t.pages_read;
          r.store_raw_bytes_written += t.raw_bytes_written;
          r.store_stored_bytes_written += t.stored_bytes_written;
          r.store_io_s += t.io_seconds;
          r.store_bytes += pages_->file_bytes();
        }
        callbacks.on_iteration(r);
      }
    }
  } catch (const TextureBackingError& e) {
    return Status::IoError(e.what());
  }
  stats.iterations = run_.iterations;
  stats.residual = run_.residual;
  stats.converged = run_.converged != 0;
  stats.diverged = Diverging(run_);
  stats.least_delivery_scale = static_cast<double>(delivery_.least);
  stats.rays = rays_;
  stats.links = links_.live();
  stats.elements = hierarchy_.live_element_count();
  stats.texture_nodes = textures_.node_count();
  stats.epsilon = options_.epsilon;
  stats.mem_budget_bytes = options_.memory_budget_bytes;
  stats.mem_resident_peak_bytes = resident_peak_ + fixed_bytes_;
  stats.simplified_clusters = simplified_clusters();
  stats.simplified_polygons = simplified_polygons_;
  stats.cutoff_depth = min_cutoff_ == UINT32_MAX ? -1 : static_cast<int>(min_cutoff_);
  if (texture_pager_) {
    stats.paged_textures = true;
    stats.texture_resident_peak_bytes = texture_pager_->resident_peak_bytes();
    stats.texture_chunks_read = textures_.chunks_loaded();
    stats.texture_shot_cache_hits = textures_.shot_cache_hits();
    stats.texture_chunks_written = texture_pager_->chunks_written();
    if (!texture_pager_->failure().empty() && stats.paging_failure.empty())
      stats.paging_failure = texture_pager_->failure();
  }
  return Status::Ok();
}

}  // namespace hrad
