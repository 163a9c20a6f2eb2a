#include "output/lit_scene_writer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "scene/gltf_stream_writer.h"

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
  float area;
};

float MaxChannel(glm::vec3 v) { return std::max({v.x, v.y, v.z}); }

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
                 float white)
      : scene_(scene), path_(path), writer_(writer), polygons_per_chunk_(std::max<uint32_t>(polygons_per_chunk, 1)),
        white_(white) {}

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
    if (!leaves_.empty() && patch.polygon != polygon_) FlushPolygon();
    polygon_ = patch.polygon;
    Leaf leaf{};
    leaf.n = static_cast<int>(n);
    for (size_t i = 0; i < n; ++i) {
      leaf.corners[i] = patch.corners[i];
      leaf.keys[i] = ParamKey(patch.params[i]);
    }
    leaf.radiosity = patch.radiosity;
    leaf.area = patch.area;
    leaves_.push_back(leaf);
  }

  // A simplified cluster as its bounding box (six outward-facing quads),
  // with its radiosity at every corner; a material per distinct mean
  // reflectance. A flat box gets a thickness of a thousandth of its
  // diagonal, so that no face is degenerate.
  void VisitCluster(const SimplifiedCluster& cluster) {
    if (!error_.ok()) return;
    if (!leaves_.empty()) FlushPolygon();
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
    if (!leaves_.empty()) FlushPolygon();
    if (!error_.ok()) return error_;
    FlushChunk();
    if (!error_.ok()) return error_;
    for (const Camera& c : scene_.cameras) HRAD_RETURN_IF_ERROR(writer_.AddCamera(c));
    return writer_.Finish();
  }

 private:
  // Adds the gathered leaves of polygon_ to the chunk, with shared vertices.
  void FlushPolygon() {
    if (!error_.ok()) return;
    vertex_of_.clear();
    vertex_keys_.clear();
    const uint32_t base = static_cast<uint32_t>(chunk_.positions.size());
    std::vector<std::array<uint32_t, 4>> corner_vertices(leaves_.size());
    for (size_t l = 0; l < leaves_.size(); ++l) {
      const Leaf& leaf = leaves_[l];
      for (int i = 0; i < leaf.n; ++i) {
        const size_t ci = static_cast<size_t>(i);
        auto [it, fresh] = vertex_of_.emplace(leaf.keys[ci], static_cast<uint32_t>(vertex_keys_.size()));
        if (fresh) {
          vertex_keys_.push_back(leaf.keys[ci]);
          chunk_.positions.push_back(leaf.corners[ci]);
        }
        corner_vertices[l][ci] = it->second;
      }
    }
    // Area-weighted sums per vertex (and plain sums, for leaves of zero area).
    const size_t nv = vertex_keys_.size();
    sum_b_.assign(nv, glm::dvec3(0.0));
    sum_a_.assign(nv, 0.0);
    sum_plain_.assign(nv, glm::dvec3(0.0));
    count_.assign(nv, 0);
    auto add = [&](uint32_t v, const Leaf& leaf) {
      sum_b_[v] += static_cast<double>(leaf.area) * glm::dvec3(leaf.radiosity);
      sum_a_[v] += static_cast<double>(leaf.area);
      sum_plain_[v] += glm::dvec3(leaf.radiosity);
      ++count_[v];
    };
    for (size_t l = 0; l < leaves_.size(); ++l)
      for (int i = 0; i < leaves_[l].n; ++i) add(corner_vertices[l][static_cast<size_t>(i)], leaves_[l]);
    if (leaves_.size() > 1) AddTJunctions(add);
    for (size_t v = 0; v < nv; ++v) {
      const glm::dvec3 b = sum_a_[v] > 0.0 ? sum_b_[v] / sum_a_[v] : sum_plain_[v] / static_cast<double>(count_[v]);
      const glm::vec3 bf(b);
      attributes_.radiosity.push_back(bf);
      attributes_.color.push_back(glm::clamp(bf / white_, 0.f, 1.f));
    }

    const uint32_t scene_material = scene_.polygon_material[polygon_];
    auto [mit, fresh] = chunk_material_.emplace(scene_material, static_cast<uint32_t>(chunk_.materials.size()));
    if (fresh) chunk_.materials.push_back(scene_.materials[scene_material]);
    const uint32_t material = mit->second;
    for (size_t l = 0; l < leaves_.size(); ++l) {
      const auto& c = corner_vertices[l];
      if (leaves_[l].n == 4) {
        chunk_.AddQuad(base + c[0], base + c[1], base + c[2], base + c[3], material);
      } else {
        chunk_.AddTriangle(base + c[0], base + c[1], base + c[2], material);
      }
    }
    leaves_.clear();
    if (chunk_.polygons.size() >= polygons_per_chunk_) FlushChunk();
  }

  // A vertex strictly inside an edge of a bigger neighbour leaf (a
  // T-junction) takes that leaf's radiosity into its mean too. Edges are
  // grouped by line and side; the leaves on one side of a line have disjoint
  // edges along it, so one binary search finds the edge that contains a point.
  template <typename Add>
  void AddTJunctions(const Add& add) {
    lines_.clear();
    for (size_t l = 0; l < leaves_.size(); ++l) {
      const Leaf& leaf = leaves_[l];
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
    for (size_t v = 0; v < vertex_keys_.size(); ++v) {
      std::array<std::pair<int64_t, int64_t>, 3> pv;
      LinePlaces(vertex_keys_[v], pv);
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
          if (e->hi > x) add(static_cast<uint32_t>(v), leaves_[e->leaf]);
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
  Status error_;

  // The chunk being filled.
  Scene chunk_;
  ChunkAttributes attributes_;
  std::map<uint32_t, uint32_t> chunk_material_;  // scene material -> chunk material
  std::map<std::array<float, 3>, uint32_t> cluster_material_;  // a simplified cluster's reflectance -> chunk material
  uint32_t chunk_index_ = 0;

  // The input polygon being gathered, and scratch space for it.
  uint32_t polygon_ = 0;
  std::vector<Leaf> leaves_;
  std::map<Key, uint32_t> vertex_of_;
  std::vector<Key> vertex_keys_;
  std::vector<glm::dvec3> sum_b_, sum_plain_;
  std::vector<double> sum_a_;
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

Status WriteLitScene(const Scene& scene, const Solution& solution, const std::string& path,
                     uint32_t polygons_per_chunk) {
  const float white = WhitePoint(scene, solution);
  auto writer = GltfStreamWriter::Create(path);
  if (!writer.ok()) return writer.status();
  LitSceneWriter lit(scene, path, **writer, polygons_per_chunk, white);
  solution.ForEachLeaf([&](const LeafPatch& patch) { lit.Visit(patch); });
  return lit.Finish();
}

Status WriteSimplifiedClusters(const Scene& scene, const Solution& solution, const std::string& path) {
  const float white = WhitePoint(scene, solution);
  auto writer = GltfStreamWriter::Create(path);
  if (!writer.ok()) return writer.status();
  LitSceneWriter lit(scene, path, **writer, 65536, white);
  solution.ForEachSimplifiedCluster([&](const SimplifiedCluster& c) { lit.VisitCluster(c); });
  return lit.Finish();
}

}  // namespace hrad
