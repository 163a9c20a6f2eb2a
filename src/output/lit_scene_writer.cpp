#include "output/lit_scene_writer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <unordered_map>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "output/direct_light.h"
#include "output/local_openness.h"
#include "geometry/polygon.h"
#include "scene/gltf_stream_writer.h"
#include "util/parallel.h"
#include "util/max_channel.h"

namespace hrad {

namespace {

// Corners are keyed by their parameter coordinates rounded to a grid of
// 2^-22: elements' parameters are dyadic (exact in float), and a few ulps of
// rounding in another Solution still land on the same key.
constexpr double kParamScale = 4194304.0;  // 2^22

using Key = std::array<int64_t, 2>;

Key ParamKey(glm::vec2 p) {
  return {std::llround(static_cast<double>(p.x) * kParamScale), std::llround(static_cast<double>(p.y) * kParamScale)};
}

// A leaf of the input polygon being gathered.
struct Leaf {
  std::array<glm::vec3, 4> corners;
  std::array<Key, 4> keys;
  int n;
  glm::vec3 radiosity;
  glm::vec3 irradiance;
  glm::vec3 direct;  // DirectLight at its corners, their mean
  float area;
  // The far surfaces' light it received (irradiance less `direct`), and
  // what a point's openness makes of it (FarShares; see FarShadows).
  glm::vec3 far = glm::vec3(0.f);
  struct FarShare {
    float share;     // of `far`, gathered over one region (an element above it, or itself)
    float per_open;  // 1 over that region's mean openness
  };
  std::vector<FarShare> far_shares;
  float reach = 0.f;  // the solve's leaf's diameter (the output's splits keep it)
  // LeafPatch::gathered and path (the output's splits keep them).
  std::vector<float> gathered;
  uint64_t path = 0;
};

// The share of a leaf's far light that a point of openness `open` (within
// the leaf's reach) gets.
float FarFactor(const Leaf& leaf, float open) {
  float f = 0.f;
  for (const Leaf::FarShare& s : leaf.far_shares) f += s.share * std::min(1.f, s.per_open * open);
  return f;
}

// One straight edge of a leaf in the parameter domain, on a line of one of
// three families: v = c (horizontal), u = c (vertical), u + v = c (the
// diagonal of a triangle), seen from one side of that line.
struct LineKey {
  int family;    // 0: v = c, 1: u = c, 2: u + v = c
  int64_t line;  // c
  int side;      // -1 or +1: where the leaf lies
  auto operator<=>(const LineKey&) const = default;
};

struct Interval {
  int64_t lo, hi;  // along the line: u for families 0 and 2, v for family 1
  uint32_t leaf;
};

// (family, c, coordinate along the line) of a parameter key.
void LinePlaces(const Key& k, std::array<std::pair<int64_t, int64_t>, 3>& out) {
  out[0] = {k[1], k[0]};
  out[1] = {k[0], k[1]};
  out[2] = {k[0] + k[1], k[0]};
}

class LitSceneWriter {
 public:
  LitSceneWriter(const Scene& scene, const std::string& path, GltfStreamWriter& writer, uint32_t polygons_per_chunk,
                 float white, const DirectLight* direct = nullptr, float direct_floor = 0.f,
                 const Solution* solution = nullptr)
      : scene_(scene), path_(path), writer_(writer), polygons_per_chunk_(std::max<uint32_t>(polygons_per_chunk, 1)),
        white_(white), direct_(direct), direct_floor_(direct_floor), solution_(solution) {}

  void Visit(const LeafPatch& patch) {
    if (!error_.ok()) return;
    const size_t n = patch.corners.size();
    if (patch.polygon >= scene_.polygon_count()) {
      error_ = Status::InvalidInput(path_ + ": leaf of polygon " + std::to_string(patch.polygon) + ", but the scene has " +
                                    std::to_string(scene_.polygon_count()) + " polygons");
      return;
    }
    if ((n != 3 && n != 4) || patch.params.size() != n) {
      error_ = Status::InvalidInput(path_ + ": leaf of polygon " + std::to_string(patch.polygon) + " has " + std::to_string(n) +
                                    " corners and " + std::to_string(patch.params.size()) + " parameters");
      return;
    }
    if (batch_.empty() || patch.polygon != batch_.back().polygon) {
      if (batch_leaves_ >= kBatchLeaves) FlushBatch();
      batch_.emplace_back();
      batch_.back().polygon = patch.polygon;
    }
    Leaf leaf{};
    leaf.n = static_cast<int>(n);
    for (size_t i = 0; i < n; ++i) {
      leaf.corners[i] = patch.corners[i];
      leaf.keys[i] = ParamKey(patch.params[i]);
    }
    leaf.radiosity = patch.radiosity;
    leaf.irradiance = patch.irradiance;
    leaf.area = patch.area;
    leaf.gathered = patch.gathered;
    leaf.path = patch.path;
    batch_.back().leaves.push_back(std::move(leaf));
    ++batch_leaves_;
  }

  // A simplified cluster as its bounding box (six outward-facing quads),
  // with its radiosity at every corner; a material per distinct mean
  // reflectance. A flat box gets a thickness of a thousandth of its
  // diagonal, so that no face is degenerate.
  void VisitCluster(const SimplifiedCluster& cluster) {
    if (!error_.ok()) return;
    FlushBatch();
    glm::vec3 lo = cluster.lo, hi = cluster.hi;
    const float pad = 0.0005f * glm::length(hi - lo);
    for (int a = 0; a < 3; ++a) {
      if (hi[a] - lo[a] < 2.f * pad) lo[a] -= pad, hi[a] += pad;
    }
    const uint32_t base = static_cast<uint32_t>(chunk_.positions.size());
    for (uint32_t i = 0; i < 8; ++i) {
      chunk_.positions.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
      attributes_.radiosity.push_back(cluster.radiosity);
      attributes_.color.push_back(glm::clamp(cluster.radiosity / white_, 0.f, 1.f));
    }
    const std::array<float, 3> key{cluster.reflectance.x, cluster.reflectance.y, cluster.reflectance.z};
    auto [it, fresh] = cluster_material_.emplace(key, static_cast<uint32_t>(chunk_.materials.size()));
    if (fresh) chunk_.materials.push_back(Material{"hrad_simplified_cluster", cluster.reflectance, glm::vec3(0.f)});
    static constexpr uint32_t kFaces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                              {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    for (const auto& f : kFaces) chunk_.AddQuad(base + f[0], base + f[1], base + f[2], base + f[3], it->second);
    if (chunk_.polygons.size() >= polygons_per_chunk_) FlushChunk();
  }

  Status Finish() {
    FlushBatch();
    if (!error_.ok()) return error_;
    FlushChunk();
    if (!error_.ok()) return error_;
    for (const Camera& c : scene_.cameras) HRAD_RETURN_IF_ERROR(writer_.AddCamera(c));
    return writer_.Finish();
  }

 private:
  // The leaves of one input polygon, gathered, and its vertices.
  struct PolygonLeaves {
    uint32_t polygon = 0;
    std::vector<Leaf> leaves;
    std::vector<Key> keys;                                // per vertex, in first-seen order
    std::vector<glm::vec3> positions;                     // per vertex
    std::vector<std::array<uint32_t, 4>> corner_vertices;  // per leaf
    std::vector<glm::vec3> direct;                        // per vertex, with a DirectLight
    std::vector<FarView> views;                           // per vertex, with FarShadows (else empty)
    bool correct = false;                                 // the direct light replaces the leaves' mean of it
  };
  // Leaves gathered before their polygons are written: the vertices and
  // their direct light are found for a batch of polygons in parallel. The
  // batch is memory the output holds beside the solution: SH solved at
  // --memory 6MiB peaked at 54.8 MB with 8192 leaves a batch, 49.2 MB with
  // 2048 and 47.9 MB with 1024 (45.1 MB with --direct-rays 0; the solve's
  // own 34.4 MB), its output 4.1, 4.9 and 5.1 s; the lit scene the same.
  static constexpr size_t kBatchLeaves = 2048;

  void FlushBatch() {
    if (!error_.ok() || batch_.empty()) return;
    ThreadPool::Default().ParallelFor(batch_.size(), 1, [&](size_t begin, size_t end) {
      std::map<Key, uint32_t> vertex_of;
      std::vector<uint32_t> emitters;
      DirectAt at;
      for (size_t i = begin; i < end; ++i) {
        PolygonLeaves& p = batch_[i];
        GatherDirect(p, emitters, at);
        IndexVertices(p, vertex_of);
        if (p.correct) {
          p.direct.resize(p.keys.size());
          for (size_t v = 0; v < p.keys.size(); ++v) p.direct[v] = at.at(p.keys[v]);
          FarShadows(p);
        }
      }
    });
    for (PolygonLeaves& p : batch_) WritePolygon(p);
    batch_.clear();
    batch_leaves_ = 0;
  }

  // Shares the corners of one polygon's leaves by their parameter keys.
  static void IndexVertices(PolygonLeaves& p, std::map<Key, uint32_t>& vertex_of) {
    vertex_of.clear();
    p.corner_vertices.resize(p.leaves.size());
    for (size_t l = 0; l < p.leaves.size(); ++l) {
      const Leaf& leaf = p.leaves[l];
      for (size_t i = 0; i < static_cast<size_t>(leaf.n); ++i) {
        auto [it, fresh] = vertex_of.emplace(leaf.keys[i], static_cast<uint32_t>(p.keys.size()));
        if (fresh) {
          p.keys.push_back(leaf.keys[i]);
          p.positions.push_back(leaf.corners[i]);
        }
        p.corner_vertices[l][i] = it->second;
      }
    }
  }

  // The direct light by corner key, gathered once a point.
  using DirectAt = std::map<Key, glm::vec3>;

  // Far light shadowed nearer than its receiver's size
  // (output/local_openness.h). What a leaf received less what was gathered
  // again at its corners (its direct light and its near field) came from
  // far surfaces, through links at the leaf and at the elements and
  // clusters above it (LeafPatch::gathered), each link's light its
  // receiver's mean. Each share is spread over its receiver (the leaf, an
  // element above it, or for the clusters' the polygon: its region) by
  // each point's openness within kShadowReach diameters of the leaf (the
  // near field's 8 radii, solver/near_field.h: a surface nearer is a near
  // emitter, whose light the near field gives, and what it covers hides
  // the far ones) over the region's mean openness, so that the region
  // keeps its light where the links saw it and loses it where they did
  // not: a floor under a shelf lit through its polygon's clusters is
  // darkened by the board 5 cm over it whatever the size of its leaves,
  // and a leaf whose own links saw the board keeps their light. A region's
  // mean openness counts as kLeastOpenness at least (a region closed in
  // whole got its light as if open, from its clusters, and keeps only a
  // share). Each share is at most 1 of the leaf's (a point is not lit by
  // what shadows its neighbours). Only with a near field (the standard
  // solver's): without one, what near surfaces reflect is in the far light
  // too, and the shooting solver's MH went from mean error +1.5% to -5.9%.
  static constexpr float kShadowReach = 4.f;   // leaf diameters
  static constexpr float kTouching = 1.f / 16;  // leaf diameters
  static constexpr float kLeastOpenness = 0.25f;
  bool FarShadowsApply() const {
    return direct_ != nullptr && direct_->far_shadows() && solution_ != nullptr && solution_->KeepsNearField();
  }
  // The reach of a leaf's shares: kShadowReach of its diameters, whatever
  // the region (the reach of a region's own size, an element's above the
  // leaf, made the openness of a room-sized reach the ratio of the few rays
  // that see anything lit beyond it, noise: MH's RMS 0.308 -> 0.327).
  static float LeafReach(const Leaf& leaf) { return kShadowReach * leaf.reach; }
  void FarShadows(PolygonLeaves& p) const {
    if (!FarShadowsApply()) return;
    if (MaxChannel(scene_.MaterialOf(p.polygon).reflectance) <= 0.f) return;
    const size_t nv = p.positions.size();
    // Each vertex looks as far as the largest of its leaves' reaches (a
    // T-junction's on the edge of a larger leaf, for that leaf, sees only
    // its own: where it saw nothing, nothing).
    std::vector<float> touching(nv, INFINITY), largest(nv, 0.f);
    for (size_t l = 0; l < p.leaves.size(); ++l) {
      Leaf& leaf = p.leaves[l];
      if (leaf.gathered.empty()) leaf.gathered.assign(1, 1.f);  // all of it over the polygon
      for (size_t i = 0; i < static_cast<size_t>(leaf.n); ++i) {
        const uint32_t v = p.corner_vertices[l][i];
        touching[v] = std::min(touching[v], kTouching * leaf.reach);
        largest[v] = std::max(largest[v], LeafReach(leaf));
      }
    }
    const auto c = scene_.Corners(p.polygon);
    const glm::vec3 normal =
        geometry::Normal(std::span<const glm::vec3>(c.data(), static_cast<size_t>(scene_.VertexCount(p.polygon))));
    // What a far surface a ray meets would bring: the same for every
    // surface that reflects (weighting each by its radiosity at the hit,
    // SH's output took 1.8 s more for RMS 0.2244 against 0.2247, the
    // Cornell box's 0.0652 against 0.0654 and at epsilon 3e-6 0.0444
    // against 0.0419), nothing from a back or a surface that reflects
    // nothing (a lamp's light is the direct light's).
    const FarLight light = [this](const Hit& hit, glm::vec3, glm::vec3 direction) {
      const auto hc = scene_.Corners(hit.polygon);
      const glm::vec3 hn = geometry::Normal(
          std::span<const glm::vec3>(hc.data(), static_cast<size_t>(scene_.VertexCount(hit.polygon))));
      if (glm::dot(hn, direction) >= 0.f) return -1.f;
      return MaxChannel(scene_.MaterialOf(hit.polygon).reflectance) > 0.f ? 1.f : 0.f;
    };
    p.views.resize(nv);
    uint64_t rays = 0;
    for (size_t v = 0; v < nv; ++v)
      p.views[v].Cast(direct_->visibility(), p.polygon, p.positions[v], normal, touching[v], largest[v], light, &rays);
    direct_->AddRays(rays);
    // Each region's mean openness over its leaves' corners: the elements
    // above the leaves by depth and path, the leaves themselves (the
    // output's splits of one together) and the polygon.
    std::unordered_map<uint64_t, std::pair<double, double>> regions;  // area, area x openness
    auto region = [](size_t depth, uint64_t path) {
      const uint64_t below = depth == 0 ? 0 : path & ((uint64_t{1} << (2 * depth)) - 1);
      return uint64_t{depth} << 58 | below;
    };
    static_assert(2 * LeafPatch::kMaxGatheredDepth <= 58);
    for (size_t l = 0; l < p.leaves.size(); ++l) {
      const Leaf& leaf = p.leaves[l];
      const float reach = LeafReach(leaf);
      float mean = 0.f;
      for (size_t i = 0; i < static_cast<size_t>(leaf.n); ++i) mean += p.views[p.corner_vertices[l][i]].Openness(reach);
      mean /= static_cast<float>(leaf.n);
      for (size_t k = 0; k < leaf.gathered.size(); ++k) {
        if (!(leaf.gathered[k] > 0.f) && k != 0) continue;
        auto& r = regions[region(k, leaf.path)];
        r.first += static_cast<double>(leaf.area);
        r.second += static_cast<double>(leaf.area) * static_cast<double>(mean);
      }
    }
    for (Leaf& leaf : p.leaves) {
      leaf.far = glm::max(leaf.irradiance - leaf.direct, glm::vec3(0.f));
      double total = 0.0;
      for (float g : leaf.gathered) total += static_cast<double>(std::max(g, 0.f));
      leaf.far_shares.clear();
      for (size_t k = 0; k < leaf.gathered.size(); ++k) {
        const bool whole = !(total > 0.0);  // nothing told apart: all of it over the polygon
        if (whole ? k != 0 : !(leaf.gathered[k] > 0.f)) continue;
        const auto& r = regions[region(k, leaf.path)];
        const float open = r.first > 0.0 ? static_cast<float>(r.second / r.first) : 1.f;
        const float share = whole ? 1.f : static_cast<float>(static_cast<double>(leaf.gathered[k]) / total);
        leaf.far_shares.push_back({share, 1.f / std::max(open, kLeastOpenness)});
      }
    }
  }

  // The light gathered at points (Leaf::direct and `at`): with a
  // DirectLight, the direct light; with a solution's near field
  // (Solution::NearFieldOf), what near surfaces reflect, added. The
  // polygon's leaves split for the output where it is not linear across
  // them (see SplitForDirectLight), its value at every corner into `at`, and
  // each leaf's mean of its corners' (Leaf::direct, the leaf's share in a
  // vertex's mean). Thread-safe.
  void GatherDirect(PolygonLeaves& p, std::vector<uint32_t>& emitters, DirectAt& at) const {
    at.clear();
    emitters.clear();
    if (MaxChannel(scene_.MaterialOf(p.polygon).reflectance) <= 0.f) return;
    const std::unique_ptr<NearFieldOfPolygon> near = solution_ ? solution_->NearFieldOf(p.polygon) : nullptr;
    if (near) {  // each leaf's mean as its own near surfaces give it
      const Material& m = scene_.MaterialOf(p.polygon);
      for (Leaf& leaf : p.leaves) {
        glm::vec3 centre(0.f);
        for (int i = 0; i < leaf.n; ++i) centre += leaf.corners[static_cast<size_t>(i)];
        const glm::vec3 shift = near->LeafShift(centre / static_cast<float>(leaf.n));
        leaf.radiosity = glm::max(leaf.radiosity + m.reflectance * shift, m.emission);
        leaf.irradiance = glm::max(leaf.irradiance + shift, glm::vec3(0.f));
      }
    }
    if (direct_) {
      double ha = 0.0, a = 0.0;
      for (const Leaf& leaf : p.leaves) {
        ha += static_cast<double>(leaf.area) * static_cast<double>(MaxChannel(leaf.irradiance));
        a += static_cast<double>(leaf.area);
      }
      const float scale = std::max(a > 0.0 ? static_cast<float>(ha / a) : 0.f, direct_floor_);
      direct_->Select(p.polygon, scale, emitters);
    }
    if (emitters.empty() && !near && !FarShadowsApply()) return;
    const uint32_t clear = emitters.empty() ? 0u : direct_->ClearMask(p.polygon, emitters);
    auto direct_at = [&](const Key& key, glm::vec3 x) {
      auto [it, fresh] = at.emplace(key, glm::vec3(0.f));
      if (fresh) {
        if (!emitters.empty()) direct_->Gather(p.polygon, emitters, {&x, 1}, {&it->second, 1}, clear);
        if (near) it->second += near->At(x);
      }
      return it->second;
    };
    // A leaf's share is its corners' mean: the mean over the leaf of the
    // linear interpolation that viewers and hrad compare make between its
    // corners (a rule exact for a quadratic's mean, which weighs the centre,
    // measured worse: the Cornell box's p99 0.52 against 0.50, one SH
    // room's RMS 1.73 against 1.34).
    auto share = [&](Leaf& leaf) {
      glm::vec3 sum(0.f);
      for (size_t i = 0; i < static_cast<size_t>(leaf.n); ++i) sum += direct_at(leaf.keys[i], leaf.corners[i]);
      leaf.direct = sum / static_cast<float>(leaf.n);
    };
    const Material& material = scene_.MaterialOf(p.polygon);
    std::vector<Leaf> out;
    out.reserve(p.leaves.size());
    for (Leaf& leaf : p.leaves) {
      for (size_t i = 0; i < static_cast<size_t>(leaf.n); ++i)
        for (size_t j = 0; j < i; ++j) leaf.reach = std::max(leaf.reach, glm::length(leaf.corners[i] - leaf.corners[j]));
      share(leaf);
      SplitForDirectLight(leaf, 0, material, direct_at, share, out);
    }
    p.leaves = std::move(out);
    p.correct = true;
  }

  // A leaf across which the direct light is not linear (at an edge's middle
  // or the centre it differs from the mean of the corners around by more
  // than kSplitTolerance of the leaf's radiosity, times the reflectance) is
  // written as its four children, up to kSplitDepth levels, so that the
  // output follows a shadow or a light's falloff that the solve's leaves
  // only averaged. The children keep their parent's radiosity plus the
  // reflectance times their share's difference from the parent's mean of
  // them: the leaf's area-weighted mean radiosity is kept.
  static constexpr int kSplitDepth = 3;
  static constexpr float kSplitTolerance = 0.1f;

  template <typename DirectAtFn, typename ShareFn>
  void SplitForDirectLight(Leaf& leaf, int depth, const Material& material, const DirectAtFn& direct_at,
                           const ShareFn& share, std::vector<Leaf>& out) const {
    const float rho = MaxChannel(material.reflectance);
    const size_t n = static_cast<size_t>(leaf.n);
    bool splittable = depth < kSplitDepth;
    for (size_t i = 0; i < n && splittable; ++i) {
      const Key& a = leaf.keys[i];
      const Key& b = leaf.keys[(i + 1) % n];
      splittable = (a[0] + b[0]) % 2 == 0 && (a[1] + b[1]) % 2 == 0 && a != b;
    }
    // Light that differs little between the corners rarely bends much
    // between them: such a leaf is not looked at closer (in one SH room, 3
    // of 4 leaves, and their middles' rays).
    const float limit = kSplitTolerance * std::max(MaxChannel(leaf.radiosity), direct_floor_);
    if (splittable) {
      glm::vec3 lo(INFINITY), hi(-INFINITY);
      for (size_t i = 0; i < n; ++i) {
        const glm::vec3 d = direct_at(leaf.keys[i], leaf.corners[i]);
        lo = glm::min(lo, d);
        hi = glm::max(hi, d);
      }
      splittable = rho * MaxChannel(hi - lo) > limit;
    }
    if (!splittable) {
      out.push_back(leaf);
      return;
    }
    // The edges' middles (m[i] between corners i and i + 1) and a quad's centre.
    std::array<Key, 4> mk;
    std::array<glm::vec3, 4> mx;
    float worst = 0.f;
    for (size_t i = 0; i < n; ++i) {
      const size_t j = (i + 1) % n;
      mk[i] = {(leaf.keys[i][0] + leaf.keys[j][0]) / 2, (leaf.keys[i][1] + leaf.keys[j][1]) / 2};
      mx[i] = 0.5f * (leaf.corners[i] + leaf.corners[j]);
      const glm::vec3 linear = 0.5f * (direct_at(leaf.keys[i], leaf.corners[i]) + direct_at(leaf.keys[j], leaf.corners[j]));
      worst = std::max(worst, MaxChannel(glm::abs(direct_at(mk[i], mx[i]) - linear)));
    }
    Key ck{};
    glm::vec3 cx(0.f);
    if (n == 4) {
      ck = {(leaf.keys[0][0] + leaf.keys[2][0]) / 2, (leaf.keys[0][1] + leaf.keys[2][1]) / 2};
      cx = 0.25f * (leaf.corners[0] + leaf.corners[1] + leaf.corners[2] + leaf.corners[3]);
      worst = std::max(worst, MaxChannel(glm::abs(direct_at(ck, cx) - leaf.direct)));
    }
    if (!(rho * worst > limit)) {
      out.push_back(leaf);
      return;
    }
    std::array<Leaf, 4> kids;
    for (Leaf& k : kids) k = leaf;
    if (n == 4) {  // (c0 m0 c m3) (m0 c1 m1 c) (c m1 c2 m2) (m3 c m2 c3), the parent's winding
      const std::array<std::array<int, 4>, 4> pick = {{{0, 4, 8, 7}, {4, 1, 5, 8}, {8, 5, 2, 6}, {7, 8, 6, 3}}};
      for (size_t k = 0; k < 4; ++k)
        for (size_t i = 0; i < 4; ++i) {
          const int q = pick[k][i];
          kids[k].keys[i] = q < 4 ? leaf.keys[static_cast<size_t>(q)] : q < 8 ? mk[static_cast<size_t>(q - 4)] : ck;
          kids[k].corners[i] = q < 4 ? leaf.corners[static_cast<size_t>(q)] : q < 8 ? mx[static_cast<size_t>(q - 4)] : cx;
        }
    } else {  // (c0 m0 m2) (m0 c1 m1) (m2 m1 c2) (m0 m1 m2)
      const std::array<std::array<int, 3>, 4> pick = {{{0, 3, 5}, {3, 1, 4}, {5, 4, 2}, {3, 4, 5}}};
      for (size_t k = 0; k < 4; ++k)
        for (size_t i = 0; i < 3; ++i) {
          const int q = pick[k][i];
          kids[k].keys[i] = q < 3 ? leaf.keys[static_cast<size_t>(q)] : mk[static_cast<size_t>(q - 3)];
          kids[k].corners[i] = q < 3 ? leaf.corners[static_cast<size_t>(q)] : mx[static_cast<size_t>(q - 3)];
        }
    }
    glm::vec3 mean(0.f);
    float area = 0.f;
    for (Leaf& k : kids) {
      k.area = n == 4 ? 0.5f * glm::length(glm::cross(k.corners[2] - k.corners[0], k.corners[3] - k.corners[1]))
                      : 0.25f * leaf.area;
      share(k);
      mean += k.area * k.direct;
      area += k.area;
    }
    if (area > 0.f) mean /= area;
    for (Leaf& k : kids) {
      k.radiosity = glm::max(leaf.radiosity + material.reflectance * (k.direct - mean), material.emission);
      k.irradiance = leaf.irradiance + (k.direct - mean);
      SplitForDirectLight(k, depth + 1, material, direct_at, share, out);
    }
  }

  // Adds one polygon's leaves to the chunk, with shared vertices.
  void WritePolygon(const PolygonLeaves& p) {
    if (!error_.ok()) return;
    const uint32_t base = static_cast<uint32_t>(chunk_.positions.size());
    chunk_.positions.insert(chunk_.positions.end(), p.positions.begin(), p.positions.end());
    const size_t nv = p.keys.size();
    // Area-weighted sums per vertex (and plain sums, for leaves of zero area).
    sum_b_.assign(nv, glm::dvec3(0.0));
    sum_a_.assign(nv, 0.0);
    sum_plain_.assign(nv, glm::dvec3(0.0));
    sum_direct_.assign(nv, glm::dvec3(0.0));
    sum_direct_plain_.assign(nv, glm::dvec3(0.0));
    sum_far_.assign(nv, glm::dvec3(0.0));
    sum_far_plain_.assign(nv, glm::dvec3(0.0));
    count_.assign(nv, 0);
    const bool shadows = !p.views.empty();
    auto add = [&](uint32_t v, const Leaf& leaf) {
      if (shadows) {  // what the vertex's openness makes of the leaf's far light (FarShadows)
        const glm::dvec3 far(leaf.far * (FarFactor(leaf, p.views[v].Openness(LeafReach(leaf))) - 1.f));
        sum_far_[v] += static_cast<double>(leaf.area) * far;
        sum_far_plain_[v] += far;
      }
      sum_b_[v] += static_cast<double>(leaf.area) * glm::dvec3(leaf.radiosity);
      sum_a_[v] += static_cast<double>(leaf.area);
      sum_plain_[v] += glm::dvec3(leaf.radiosity);
      sum_direct_[v] += static_cast<double>(leaf.area) * glm::dvec3(leaf.direct);
      sum_direct_plain_[v] += glm::dvec3(leaf.direct);
      ++count_[v];
    };
    for (size_t l = 0; l < p.leaves.size(); ++l)
      for (size_t i = 0; i < static_cast<size_t>(p.leaves[l].n); ++i) add(p.corner_vertices[l][i], p.leaves[l]);
    if (p.leaves.size() > 1) AddTJunctions(p, add);
    const Material& mat = scene_.MaterialOf(p.polygon);
    for (size_t v = 0; v < nv; ++v) {
      const bool by_area = sum_a_[v] > 0.0;
      const double w = by_area ? 1.0 / sum_a_[v] : 1.0 / static_cast<double>(count_[v]);
      glm::dvec3 b = (by_area ? sum_b_[v] : sum_plain_[v]) * w;
      if (p.correct) {
        // The leaves' mean of the direct light replaced by the vertex's own.
        const glm::dvec3 averaged = (by_area ? sum_direct_[v] : sum_direct_plain_[v]) * w;
        const glm::dvec3 far = shadows ? (by_area ? sum_far_[v] : sum_far_plain_[v]) * w : glm::dvec3(0.0);
        b = glm::max(b + glm::dvec3(mat.reflectance) * (glm::dvec3(p.direct[v]) - averaged + far),
                     glm::dvec3(mat.emission));
      }
      const glm::vec3 bf(b);
      attributes_.radiosity.push_back(bf);
      attributes_.color.push_back(glm::clamp(bf / white_, 0.f, 1.f));
    }

    const uint32_t scene_material = scene_.polygon_material[p.polygon];
    auto [mit, fresh] = chunk_material_.emplace(scene_material, static_cast<uint32_t>(chunk_.materials.size()));
    if (fresh) chunk_.materials.push_back(scene_.materials[scene_material]);
    const uint32_t material = mit->second;
    for (size_t l = 0; l < p.leaves.size(); ++l) {
      const auto& c = p.corner_vertices[l];
      if (p.leaves[l].n == 4) {
        chunk_.AddQuad(base + c[0], base + c[1], base + c[2], base + c[3], material);
      } else {
        chunk_.AddTriangle(base + c[0], base + c[1], base + c[2], material);
      }
    }
    if (chunk_.polygons.size() >= polygons_per_chunk_) FlushChunk();
  }

  // A vertex strictly inside an edge of a bigger neighbour leaf (a
  // T-junction) takes that leaf's radiosity into its mean too. Edges are
  // grouped by line and side; the leaves on one side of a line have disjoint
  // edges along it, so one binary search finds the edge that contains a point.
  template <typename Add>
  void AddTJunctions(const PolygonLeaves& p, const Add& add) {
    lines_.clear();
    for (size_t l = 0; l < p.leaves.size(); ++l) {
      const Leaf& leaf = p.leaves[l];
      for (int i = 0; i < leaf.n; ++i) {
        const Key& a = leaf.keys[static_cast<size_t>(i)];
        const Key& b = leaf.keys[static_cast<size_t>((i + 1) % leaf.n)];
        std::array<std::pair<int64_t, int64_t>, 3> pa, pb;
        LinePlaces(a, pa);
        LinePlaces(b, pb);
        for (int f = 0; f < 3; ++f) {
          const size_t fi = static_cast<size_t>(f);
          if (pa[fi].first != pb[fi].first || pa[fi].second == pb[fi].second) continue;
          // The side: where the leaf's other corners lie.
          int side = 0;
          for (int j = 0; j < leaf.n && side == 0; ++j) {
            std::array<std::pair<int64_t, int64_t>, 3> pj;
            LinePlaces(leaf.keys[static_cast<size_t>(j)], pj);
            if (pj[fi].first != pa[fi].first) side = pj[fi].first > pa[fi].first ? 1 : -1;
          }
          if (side == 0) continue;  // a degenerate leaf
          lines_[LineKey{f, pa[fi].first, side}].push_back(
              {std::min(pa[fi].second, pb[fi].second), std::max(pa[fi].second, pb[fi].second),
               static_cast<uint32_t>(l)});
          break;
        }
      }
    }
    for (auto& [line, edges] : lines_)
      std::sort(edges.begin(), edges.end(), [](const Interval& x, const Interval& y) { return x.lo < y.lo; });
    for (size_t v = 0; v < p.keys.size(); ++v) {
      std::array<std::pair<int64_t, int64_t>, 3> pv;
      LinePlaces(p.keys[v], pv);
      for (int f = 0; f < 3; ++f) {
        for (int side : {-1, 1}) {
          auto it = lines_.find(LineKey{f, pv[static_cast<size_t>(f)].first, side});
          if (it == lines_.end()) continue;
          const int64_t x = pv[static_cast<size_t>(f)].second;
          const auto& edges = it->second;
          // The last edge starting before x.
          auto e = std::partition_point(edges.begin(), edges.end(), [x](const Interval& i) { return i.lo < x; });
          if (e == edges.begin()) continue;
          --e;
          if (e->hi > x) add(static_cast<uint32_t>(v), p.leaves[e->leaf]);
        }
      }
    }
  }

  void FlushChunk() {
    if (!error_.ok() || chunk_.polygons.empty()) return;
    error_ = writer_.AddChunk("lit_" + std::to_string(chunk_index_++), chunk_, attributes_);
    chunk_ = Scene{};
    attributes_ = ChunkAttributes{};
    chunk_material_.clear();
    cluster_material_.clear();
  }

  const Scene& scene_;
  const std::string& path_;
  GltfStreamWriter& writer_;
  const uint32_t polygons_per_chunk_;
  const float white_;
  const DirectLight* direct_;  // null: no direct light gathered at the vertices
  const float direct_floor_;   // the least irradiance scale an emitter is selected against
  const Solution* solution_;   // its near field gathered at the vertices (null: none)

  Status error_;

  // The chunk being filled.
  Scene chunk_;
  ChunkAttributes attributes_;
  std::map<uint32_t, uint32_t> chunk_material_;  // scene material -> chunk material
  std::map<std::array<float, 3>, uint32_t> cluster_material_;  // a simplified cluster's reflectance -> chunk material
  uint32_t chunk_index_ = 0;

  // The polygons gathered and not yet written, and scratch space for them.
  std::vector<PolygonLeaves> batch_;
  size_t batch_leaves_ = 0;
  std::vector<glm::dvec3> sum_b_, sum_plain_;
  std::vector<double> sum_a_;
  std::vector<glm::dvec3> sum_direct_, sum_direct_plain_, sum_far_, sum_far_plain_;
  std::vector<uint32_t> count_;
  std::map<LineKey, std::vector<Interval>> lines_;
};

// The exposure: the brightest non-emitter leaf or simplified cluster maps to 1.
float WhitePoint(const Scene& scene, const Solution& solution) {
  float white_non_emitter = 0.f, white_all = 0.f;
  solution.ForEachLeaf([&](const LeafPatch& patch) {
    const float b = MaxChannel(patch.radiosity);
    if (!std::isfinite(b)) return;  // refused below, when the leaf is written
    white_all = std::max(white_all, b);
    if (patch.polygon < scene.polygon_count() && !scene.MaterialOf(patch.polygon).IsEmitter())
      white_non_emitter = std::max(white_non_emitter, b);
  });
  solution.ForEachSimplifiedCluster([&](const SimplifiedCluster& c) {  // they hold no emitter
    if (std::isfinite(MaxChannel(c.radiosity))) white_non_emitter = std::max(white_non_emitter, MaxChannel(c.radiosity));
  });
  return white_non_emitter > 0.f ? white_non_emitter : white_all > 0.f ? white_all : 1.f;
}

}  // namespace

namespace {

Status WriteLitSceneOrThrow(const Scene& scene, const Solution& solution, const std::string& path,
                            uint32_t polygons_per_chunk, const DirectLight* direct) {
  const float white = WhitePoint(scene, solution);
  float direct_floor = 0.f;
  if (direct) {  // a hundredth of the mean irradiance of the scene's surfaces
    double ha = 0.0, a = 0.0;
    solution.ForEachLeaf([&](const LeafPatch& patch) {
      const float h = MaxChannel(patch.irradiance);
      if (!std::isfinite(h) || !std::isfinite(patch.area)) return;
      ha += static_cast<double>(patch.area) * static_cast<double>(h);
      a += static_cast<double>(patch.area);
    });
    direct_floor = a > 0.0 ? static_cast<float>(1e-2 * ha / a) : 0.f;
  }
  auto writer = GltfStreamWriter::Create(path);
  if (!writer.ok()) return writer.status();
  LitSceneWriter lit(scene, path, **writer, polygons_per_chunk, white, direct, direct_floor, &solution);
  solution.ForEachLeaf([&](const LeafPatch& patch) { lit.Visit(patch); });
  return lit.Finish();
}

}  // namespace

Status WriteLitScene(const Scene& scene, const Solution& solution, const std::string& path,
                     uint32_t polygons_per_chunk, const DirectLight* direct) {
  // A solution whose textures are paged reads them back as it is walked;
  // a page that cannot be read ends the writing (the file being written is
  // a temporary one, removed: nothing at `path` is touched).
  try {
    return WriteLitSceneOrThrow(scene, solution, path, polygons_per_chunk, direct);
  } catch (const std::runtime_error& e) {
    return Status::IoError(path + ": the solution could not be read: " + e.what());
  }
}

uint32_t LitChunkPolygons(uint64_t memory_budget_bytes) {
  constexpr uint64_t kMost = 65536, kLeast = 1024;
  if (memory_budget_bytes == 0) return kMost;
  return static_cast<uint32_t>(std::clamp(memory_budget_bytes / 16 / kLitChunkBytesPerPolygon, kLeast, kMost));
}

Status WriteSimplifiedClusters(const Scene& scene, const Solution& solution, const std::string& path) {
  float white = 1.f;
  try {  // WriteLitScene's reason
    white = WhitePoint(scene, solution);
  } catch (const std::runtime_error& e) {
    return Status::IoError(path + ": the solution could not be read: " + e.what());
  }
  auto writer = GltfStreamWriter::Create(path);
  if (!writer.ok()) return writer.status();
  LitSceneWriter lit(scene, path, **writer, 65536, white);
  solution.ForEachSimplifiedCluster([&](const SimplifiedCluster& c) { lit.VisitCluster(c); });
  return lit.Finish();
}

}  // namespace hrad
