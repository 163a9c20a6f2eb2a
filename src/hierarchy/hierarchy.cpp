#include "hierarchy/hierarchy.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <numeric>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "util/check.h"
#include "util/pool_growth.h"
#include "util/random.h"

namespace hrad {

namespace {

// A cluster sample's parameters on its polygon (drawn after the polygon's
// draw, one UniformDouble): a point well inside the polygon (away from
// edges, where rays graze).
glm::vec2 DrawSampleParams(Rng& rng, bool quad) {
  float a = 0.15f + 0.7f * rng.Uniform(), b = 0.15f + 0.7f * rng.Uniform();
  if (!quad && a + b > 0.9f) a *= 0.45f, b *= 0.45f;
  return {a, b};
}

// Draws per sample: the polygon's (UniformDouble) and DrawSampleParams' two.
// (Rng::UniformDouble and Uniform take one Next() each.)
constexpr uint32_t kDrawsPerSample = 3;

std::atomic<uint64_t> g_instances{0};

}  // namespace

Hierarchy::Hierarchy(const Scene& scene, const HierarchyOptions& options)
    : scene_(&scene),
      instance_(g_instances.fetch_add(1, std::memory_order_relaxed) + 1),
      sample_seed_(options.seed),
      samples_per_cluster_(options.samples_per_cluster) {
  const auto n = static_cast<uint32_t>(scene.polygon_count());
  // Input polygons are elements 0..n-1 (implicit but for their first child).
  root_child_.assign(n, kNoChild);
  element_area_.resize(n);
  std::vector<glm::vec3> centroids(n);
  for (uint32_t p = 0; p < n; ++p) {
    auto c = scene.Corners(p);
    std::span<const glm::vec3> corners(c.data(), static_cast<size_t>(scene.VertexCount(p)));
    element_area_[p] = static_cast<float>(geometry::Area(corners));
    centroids[p] = geometry::Centroid(corners);
  }
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  polygon_cluster_.assign(n, 0);
  clusters_.reserve(n / std::max(1u, options.max_polygons_per_leaf_cluster) * 2 + 1);
  const uint32_t root = BuildClusters(order, centroids, options);
  HRAD_CHECK(root == 0);
  clusters_.shrink_to_fit();
  cluster_children_.shrink_to_fit();
  if (options.cached_normals) {
    std::vector<glm::vec3> normals(n);
    for (uint32_t p = 0; p < n; ++p) normals[p] = Normal(p);  // from the corners while the table is empty
    polygon_normal_ = std::move(normals);
  }
  if (options.directional_clusters) {
    // Bottom-up: a cluster's children come after it in clusters_.
    cluster_normal_area_.assign(clusters_.size(), glm::vec3(0.f));
    for (size_t c = clusters_.size(); c-- > 0;)
      for (NodeId child : children(clusters_[c])) {
        if (child.is_cluster()) {
          HRAD_CHECK(child.index() > c);
          cluster_normal_area_[c] += cluster_normal_area_[child.index()];
        } else {
          cluster_normal_area_[c] += Normal(child.index()) * element_area_[child.index()];
        }
      }
  }
}

// Builds the cluster for `polygons` (a range of the permuted polygon order)
// and returns its index.
uint32_t Hierarchy::BuildClusters(std::span<uint32_t> polygons, const std::vector<glm::vec3>& centroids,
                                  const HierarchyOptions& options) {
  // Pre-order: a cluster's slot is taken before its children's, so the root is 0.
  const auto self = static_cast<uint32_t>(clusters_.size());
  clusters_.push_back({});

  // Bounds, area and reflectance of everything below.
  ClusterNode node{};
  node.lo = glm::vec3(INFINITY);
  node.hi = glm::vec3(-INFINITY);
  node.rho_area = glm::vec3(0.f);
  node.area = 0.f;
  const Scene& scene = *scene_;
  for (uint32_t p : polygons) {
    const auto& idx = scene.polygons[p];
    for (int k = 0; k < scene.VertexCount(p); ++k) {
      node.lo = glm::min(node.lo, scene.positions[idx[static_cast<size_t>(k)]]);
      node.hi = glm::max(node.hi, scene.positions[idx[static_cast<size_t>(k)]]);
    }
    node.area += element_area_[p];
    node.rho_area += scene.MaterialOf(p).reflectance * element_area_[p];
  }
  if (polygons.empty()) node.lo = node.hi = glm::vec3(0.f);

  if (polygons.size() <= options.max_polygons_per_leaf_cluster) {
    node.first_child = static_cast<uint32_t>(cluster_children_.size());
    node.child_count = static_cast<uint32_t>(polygons.size());
    for (uint32_t p : polygons) {
      cluster_children_.push_back(NodeId::Element(p));
      polygon_cluster_[p] = self;
    }
  } else {
    // Median split of centroids along the bounds' longest axis.
    glm::vec3 extent = node.hi - node.lo;
    int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    size_t mid = polygons.size() / 2;
    std::nth_element(polygons.begin(), polygons.begin() + static_cast<ptrdiff_t>(mid), polygons.end(),
                     [&](uint32_t a, uint32_t b) {
                       return centroids[a][axis] < centroids[b][axis] ||
                              (centroids[a][axis] == centroids[b][axis] && a < b);
                     });
    uint32_t left = BuildClusters(polygons.subspan(0, mid), centroids, options);
    uint32_t right = BuildClusters(polygons.subspan(mid), centroids, options);
    node.first_child = static_cast<uint32_t>(cluster_children_.size());
    node.child_count = 2;
    cluster_children_.push_back(NodeId::Cluster(left));
    cluster_children_.push_back(NodeId::Cluster(right));
  }
  clusters_[self] = node;
  return self;
}

uint32_t Hierarchy::CommonCluster(NodeId a, NodeId b) const {
  const uint32_t x = ClusterOf(a), y = ClusterOf(b);
  // Down from the root. Pre-order: an inner cluster c's first child is
  // c + 1, whose subtree holds the indices up to the second child's.
  uint32_t c = 0;
  for (;;) {
    if (x == c || y == c) return c;
    const ClusterNode& node = clusters_[c];
    if (node.child_count != 2 || !cluster_children_[node.first_child].is_cluster()) return c;
    const uint32_t second = cluster_children_[node.first_child + 1].index();
    if (x < second && y < second) {
      c = c + 1;
    } else if (x >= second && y >= second) {
      c = second;
    } else {
      return c;
    }
  }
}

uint32_t Hierarchy::PolygonAtArea(uint32_t cluster, double target) const {
  for (;;) {
    const ClusterNode& node = clusters_[cluster];
    const std::span<const NodeId> kids = children(node);
    HRAD_CHECK(!kids.empty());
    if (!kids[0].is_cluster()) {
      // A leaf cluster: its polygons in order (the last takes what rounding
      // leaves past the sum of their areas).
      for (size_t i = 0; i + 1 < kids.size(); ++i) {
        const double a = static_cast<double>(element_area_[kids[i].index()]);
        if (target < a) return kids[i].index();
        target -= a;
      }
      return kids.back().index();
    }
    // An inner cluster: two clusters, neither empty (median splits of more
    // than max_polygons_per_leaf_cluster polygons).
    const double left = static_cast<double>(clusters_[kids[0].index()].area);
    if (target < left) {
      cluster = kids[0].index();
    } else {
      target -= left;
      cluster = kids[1].index();
    }
  }
}

SamplePlace Hierarchy::DrawSample(uint32_t cluster, uint32_t k, Rng& rng) const {
  const double area = static_cast<double>(clusters_[cluster].area);
  const double target = (k + rng.UniformDouble()) / samples_per_cluster_ * area;
  const uint32_t polygon = PolygonAtArea(cluster, target);
  const glm::vec2 ab = DrawSampleParams(rng, scene_->IsQuad(polygon));
  return {polygon, ab.x, ab.y};
}

SamplePlace Hierarchy::SamplePlaceOf(uint32_t cluster, uint32_t k) const {
  HRAD_CHECK(k < sample_count(cluster));
  Rng rng(sample_seed_, cluster);
  for (uint32_t d = 0; d < kDrawsPerSample * k; ++d) rng.Next();
  return DrawSample(cluster, k, rng);
}

ClusterSample Hierarchy::Sample(uint32_t cluster, uint32_t k) const {
  const SamplePlace s = SamplePlaceOf(cluster, k);
  return {PointOnPolygon(s.polygon, s.a, s.b), Normal(s.polygon)};
}

uint32_t Hierarchy::Samples(uint32_t cluster, std::span<ClusterSample> out) const {
  const auto n = static_cast<uint32_t>(std::min<size_t>(sample_count(cluster), out.size()));
  Rng rng(sample_seed_, cluster);
  for (uint32_t k = 0; k < n; ++k) {
    const SamplePlace s = DrawSample(cluster, k, rng);
    out[k] = {PointOnPolygon(s.polygon, s.a, s.b), Normal(s.polygon)};
  }
  return n;
}

uint32_t Hierarchy::SamplePlaces(uint32_t cluster, std::span<SamplePlace> out) const {
  const auto n = static_cast<uint32_t>(std::min<size_t>(sample_count(cluster), out.size()));
  Rng rng(sample_seed_, cluster);
  for (uint32_t k = 0; k < n; ++k) out[k] = DrawSample(cluster, k, rng);
  return n;
}

ElementNode Hierarchy::ChildPlacement(const ElementNode& parent, uint32_t k, bool quad) {
  const float h = 0.5f * parent.s;
  ElementNode c;
  c.polygon = parent.polygon;
  c.s = h;
  c.flags = parent.flags;
  if (quad) {
    c.u = parent.u + ((k == 1 || k == 2) ? h : 0.f);
    c.v = parent.v + (k >= 2 ? h : 0.f);
    return c;
  }
  // Three corner triangles keep the orientation, the middle one flips.
  const float dir = (parent.flags & ElementNode::kFlipped) ? -1.f : 1.f;
  c.u = parent.u + ((k == 1 || k == 3) ? dir * h : 0.f);
  c.v = parent.v + ((k == 2 || k == 3) ? dir * h : 0.f);
  if (k == 3) c.flags ^= ElementNode::kFlipped;
  return c;
}

void Hierarchy::set_first_child(uint32_t e, uint32_t first) {
  if (e < root_child_.size()) {
    root_child_[e] = first;
  } else {
    subdivided(e).first_child = first;
  }
}

uint32_t Hierarchy::Subdivide(uint32_t e) {
  HRAD_CHECK(IsLeaf(e));
  const ElementNode parent = element(e);
  const bool quad = scene_->IsQuad(parent.polygon);
  uint32_t first;
  if (!free_blocks_.empty()) {
    first = free_blocks_.back();
    free_blocks_.pop_back();
  } else {
    first = static_cast<uint32_t>(element_count());
    // Grow by an eighth, not by doubling: the pool's capacity is what a
    // memory budget is held to.
    if (elements_.size() + 4 > elements_.capacity()) {
      elements_.reserve(hrad::GrownCapacity(elements_.capacity()));
      element_area_.reserve(root_child_.size() + elements_.capacity());
    }
    elements_.resize(elements_.size() + 4);
    element_area_.resize(element_area_.size() + 4);
  }
  for (uint32_t k = 0; k < 4; ++k) {
    subdivided(first + k) = ChildPlacement(parent, k, quad);
    std::array<glm::vec3, 4> c;
    const int n = Corners(first + k, c);
    element_area_[first + k] =
        static_cast<float>(geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(n))));
  }
  set_first_child(e, first);
  return first;
}

void Hierarchy::Collapse(uint32_t e) {
  const uint32_t first = first_child(e);
  if (first == kNoChild) return;
  for (uint32_t k = 0; k < 4; ++k) Collapse(first + k);
  set_first_child(e, kNoChild);
  free_blocks_.push_back(first);
}

uint64_t Hierarchy::PlaceKey(uint32_t e) const {
  const ElementNode el = element(e);
  auto bits = [](float f) {
    uint32_t b;
    std::memcpy(&b, &f, sizeof b);
    return static_cast<uint64_t>(b);
  };
  uint64_t k = Rng(static_cast<uint64_t>(el.polygon) << 1 | (el.flags & ElementNode::kFlipped)).Next();
  k = Rng(k ^ (bits(el.u) << 32 | bits(el.v))).Next();
  return Rng(k ^ bits(el.s)).Next();
}

void Hierarchy::PlacementParams(const ElementNode& el, bool quad, std::vector<glm::vec2>& out) {
  if (quad) {
    out = {{el.u, el.v}, {el.u + el.s, el.v}, {el.u + el.s, el.v + el.s}, {el.u, el.v + el.s}};
    return;
  }
  const float d = (el.flags & ElementNode::kFlipped) ? -el.s : el.s;
  out = {{el.u, el.v}, {el.u + d, el.v}, {el.u, el.v + d}};
}

int Hierarchy::PlacementCorners(const ElementNode& el, std::array<glm::vec3, 4>& out) const {
  if (scene_->IsQuad(el.polygon)) {
    out[0] = PointOnPolygon(el.polygon, el.u, el.v);
    out[1] = PointOnPolygon(el.polygon, el.u + el.s, el.v);
    out[2] = PointOnPolygon(el.polygon, el.u + el.s, el.v + el.s);
    out[3] = PointOnPolygon(el.polygon, el.u, el.v + el.s);
    return 4;
  }
  const float d = (el.flags & ElementNode::kFlipped) ? -el.s : el.s;
  out[0] = PointOnPolygon(el.polygon, el.u, el.v);
  out[1] = PointOnPolygon(el.polygon, el.u + d, el.v);
  out[2] = PointOnPolygon(el.polygon, el.u, el.v + d);
  out[3] = out[2];
  return 3;
}

glm::vec3 Hierarchy::PointOnPolygon(uint32_t polygon, float u, float v) const {
  auto p = scene_->Corners(polygon);
  if (scene_->IsQuad(polygon))
    return (1.f - u) * (1.f - v) * p[0] + u * (1.f - v) * p[1] + u * v * p[2] + (1.f - u) * v * p[3];
  return p[0] + u * (p[1] - p[0]) + v * (p[2] - p[0]);
}

int Hierarchy::Corners(uint32_t e, std::array<glm::vec3, 4>& out) const { return PlacementCorners(element(e), out); }

glm::vec3 Hierarchy::Normal(uint32_t e) const {
  const uint32_t p = polygon_of(e);
  if (!polygon_normal_.empty()) return polygon_normal_[p];
  auto c = scene_->Corners(p);
  return geometry::Normal(std::span<const glm::vec3>(c.data(), static_cast<size_t>(scene_->VertexCount(p))));
}

float Hierarchy::ProjectedArea(uint32_t cluster, glm::vec3 w) const {
  const ClusterNode& c = clusters_[cluster];
  if (cluster_normal_area_.empty()) return 0.25f * c.area;
  const glm::vec3 normal_area = cluster_normal_area_[cluster];
  const float flat = glm::length(normal_area);
  return std::max(0.f, c.area - flat) * 0.25f + std::max(0.f, glm::dot(normal_area, w));
}

glm::vec3 Hierarchy::Center(NodeId node) const {
  if (node.is_cluster()) {
    const ClusterNode& c = clusters_[node.index()];
    return 0.5f * (c.lo + c.hi);
  }
  std::array<glm::vec3, 4> c;
  int n = Corners(node.index(), c);
  return geometry::Centroid(std::span<const glm::vec3>(c.data(), static_cast<size_t>(n)));
}

float Hierarchy::Radius(NodeId node) const {
  if (node.is_cluster()) {
    const ClusterNode& c = clusters_[node.index()];
    return 0.5f * glm::length(c.hi - c.lo);
  }
  std::array<glm::vec3, 4> c;
  int n = Corners(node.index(), c);
  float d = 0.f;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) d = std::max(d, glm::length(c[static_cast<size_t>(i)] - c[static_cast<size_t>(j)]));
  return 0.5f * d;
}

float Hierarchy::NodeArea(NodeId node) const {
  return node.is_cluster() ? clusters_[node.index()].area : Area(node.index());
}

glm::vec3 Hierarchy::Reflectance(NodeId node) const {
  if (node.is_cluster()) {
    const ClusterNode& c = clusters_[node.index()];
    return c.area > 0.f ? c.rho_area / c.area : glm::vec3(0.f);
  }
  return scene_->MaterialOf(polygon_of(node.index())).reflectance;
}

glm::vec2 Hierarchy::ParamAt(uint32_t polygon, glm::vec3 point) const {
  auto p = scene_->Corners(polygon);
  const glm::dvec3 x(point), p0(p[0]), p1(p[1]), p2(p[2]), p3(p[3]);
  if (!scene_->IsQuad(polygon)) {
    // Least squares in the triangle's plane: x - p0 = u e1 + v e2.
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0, r = x - p0;
    const double a = glm::dot(e1, e1), b = glm::dot(e1, e2), c = glm::dot(e2, e2);
    const double det = a * c - b * b;
    if (!(det > 0.0)) return {0.f, 0.f};
    double u = (c * glm::dot(r, e1) - b * glm::dot(r, e2)) / det;
    double v = (a * glm::dot(r, e2) - b * glm::dot(r, e1)) / det;
    u = std::clamp(u, 0.0, 1.0), v = std::clamp(v, 0.0, 1.0);
    if (u + v > 1.0) {
      const double s = u + v;
      u /= s, v /= s;
    }
    return {static_cast<float>(u), static_cast<float>(v)};
  }
  // Gauss-Newton on the bilinear map (planar convex quad: converges in a few steps).
  double u = 0.5, v = 0.5;
  for (int it = 0; it < 8; ++it) {
    const glm::dvec3 q = (1 - u) * (1 - v) * p0 + u * (1 - v) * p1 + u * v * p2 + (1 - u) * v * p3;
    const glm::dvec3 du = (1 - v) * (p1 - p0) + v * (p2 - p3), dv = (1 - u) * (p3 - p0) + u * (p2 - p1);
    const glm::dvec3 r = x - q;
    const double a = glm::dot(du, du), b = glm::dot(du, dv), c = glm::dot(dv, dv);
    const double det = a * c - b * b;
    if (!(det > 0.0)) break;
    u += (c * glm::dot(r, du) - b * glm::dot(r, dv)) / det;
    v += (a * glm::dot(r, dv) - b * glm::dot(r, du)) / det;
    u = std::clamp(u, 0.0, 1.0), v = std::clamp(v, 0.0, 1.0);
  }
  return {static_cast<float>(u), static_cast<float>(v)};
}

uint32_t Hierarchy::ChildAt(const ElementNode& el, bool quad, float u, float v) {
  const float h = 0.5f * el.s;
  if (quad) {
    const bool right = u >= el.u + h, top = v >= el.v + h;
    return top ? (right ? 2u : 3u) : (right ? 1u : 0u);
  }
  // Local coordinates in the parent's frame (flipped frames mirror).
  const float sign = (el.flags & ElementNode::kFlipped) ? -1.f : 1.f;
  const float lu = sign * (u - el.u), lv = sign * (v - el.v);
  if (lu >= h) return 1;
  if (lv >= h) return 2;
  if (lu + lv <= h) return 0;
  return 3;
}

uint32_t Hierarchy::LeafAt(uint32_t polygon, float u, float v) const {
  uint32_t e = polygon;
  const bool quad = scene_->IsQuad(polygon);
  while (!IsLeaf(e)) e = first_child(e) + ChildAt(element(e), quad, u, v);
  return e;
}

size_t Hierarchy::SubdivideGrowthBytes() const {
  if (!free_blocks_.empty() || elements_.size() + 4 <= elements_.capacity()) return 0;
  return (hrad::GrownCapacity(elements_.capacity()) - elements_.capacity()) * (sizeof(ElementNode) + sizeof(float));
}

void Hierarchy::ReleaseClusters() {
  clusters_ = {};
  cluster_children_ = {};
  polygon_cluster_ = {};
  cluster_normal_area_ = {};
}

void Hierarchy::ReleaseSubdivision() {
  root_child_.assign(root_child_.size(), kNoChild);
  elements_ = {};
  element_area_.resize(root_child_.size());
  element_area_.shrink_to_fit();
  free_blocks_ = {};
}

size_t Hierarchy::cluster_bytes() const {
  return clusters_.capacity() * sizeof(ClusterNode) + cluster_children_.capacity() * sizeof(NodeId) +
         polygon_cluster_.capacity() * sizeof(uint32_t) + cluster_normal_area_.capacity() * sizeof(glm::vec3);
}

size_t Hierarchy::element_bytes() const {
  return root_child_.capacity() * sizeof(uint32_t) + elements_.capacity() * sizeof(ElementNode) +
         element_area_.capacity() * sizeof(float) + free_blocks_.capacity() * sizeof(uint32_t) +
         polygon_normal_.capacity() * sizeof(glm::vec3);
}

}  // namespace hrad
