#include "output/direct_light.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>
#include <queue>
#include <tuple>
#include <utility>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "transport/clear_shaft.h"
#include "transport/form_factor.h"
#include "util/max_channel.h"

namespace hrad {

namespace {

constexpr uint32_t kLeafEmitters = 4;

// The bounding sphere's radius about the centroid.
float Radius(std::span<const glm::vec3> c, glm::vec3 centroid) {
  float r = 0.f;
  for (const glm::vec3& p : c) r = std::max(r, glm::length(p - centroid));
  return r;
}

// Whether any corner of `c` lies strictly in front of the plane (p, n).
bool AnyInFront(std::span<const glm::vec3> c, glm::vec3 p, glm::vec3 n) {
  for (const glm::vec3& q : c)
    if (glm::dot(n, q - p) > 0.f) return true;
  return false;
}

// Irradiance bound of a source of strength E x A seen across `gap`.
float Bound(float strength, float gap) {
  return gap > 0.f ? strength / (std::numbers::pi_v<float> * gap * gap) : INFINITY;
}

uint64_t PointSeed(uint64_t seed, glm::vec3 x, uint32_t emitter) {
  uint32_t bits[3];
  std::memcpy(bits, &x, sizeof bits);
  uint64_t h = (seed + 1) * 0x9E3779B97F4A7C15ull ^ (uint64_t{emitter} << 17);
  for (uint32_t b : bits) {
    h = (h ^ b) * 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
  }
  return h;
}

}  // namespace

DirectLight::DirectLight(const Scene& scene, const Visibility& visibility, const DirectLightOptions& options)
    : scene_(scene), visibility_(visibility), options_(options) {
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    const Material& m = scene.MaterialOf(p);
    if (!m.IsEmitter()) continue;
    Emitter e{};
    e.polygon = p;
    e.n = scene.VertexCount(p);
    e.corners = scene.Corners(p);
    const std::span<const glm::vec3> c(e.corners.data(), static_cast<size_t>(e.n));
    e.centroid = geometry::Centroid(c);
    e.normal = geometry::Normal(c);
    e.emission = m.emission;
    e.radius = Radius(c, e.centroid);
    e.area = static_cast<float>(geometry::Area(c));
    e.strength = MaxChannel(m.emission) * e.area;
    if (e.area > 0.f && std::isfinite(e.strength)) emitters_.push_back(e);
  }
  if (!emitters_.empty()) BuildTree(0, static_cast<uint32_t>(emitters_.size()));
}

uint32_t DirectLight::BuildTree(uint32_t first, uint32_t count) {
  const uint32_t index = static_cast<uint32_t>(nodes_.size());
  nodes_.push_back({});
  Node node{glm::vec3(INFINITY), glm::vec3(-INFINITY), 0.f, first, count};
  glm::vec3 clo(INFINITY), chi(-INFINITY);  // the centroids' bounds
  for (uint32_t i = first; i < first + count; ++i) {
    const Emitter& e = emitters_[i];
    node.lo = glm::min(node.lo, e.centroid - e.radius);
    node.hi = glm::max(node.hi, e.centroid + e.radius);
    node.strength = std::max(node.strength, e.strength);
    clo = glm::min(clo, e.centroid);
    chi = glm::max(chi, e.centroid);
  }
  if (count > kLeafEmitters) {
    const glm::vec3 extent = chi - clo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
    const uint32_t half = count / 2;
    std::nth_element(emitters_.begin() + first, emitters_.begin() + first + half, emitters_.begin() + first + count,
                     [axis](const Emitter& a, const Emitter& b) {
                       return a.centroid[axis] != b.centroid[axis] ? a.centroid[axis] < b.centroid[axis]
                                                                   : a.polygon < b.polygon;
                     });
    node.left = BuildTree(first, half);
    node.right = BuildTree(first + half, count - half);
  }
  nodes_[index] = node;
  return index;
}

void DirectLight::Select(uint32_t polygon, float scale, std::vector<uint32_t>& out) const {
  out.clear();
  if (nodes_.empty() || options_.max_emitters <= 0) return;
  const std::array<glm::vec3, 4> corners = scene_.Corners(polygon);
  const std::span<const glm::vec3> c(corners.data(), static_cast<size_t>(scene_.VertexCount(polygon)));
  const glm::vec3 centroid = geometry::Centroid(c), normal = geometry::Normal(c);
  const float radius = Radius(c, centroid);
  const float floor = static_cast<float>(options_.cutoff) * std::max(scale, 0.f);
  const size_t k = static_cast<size_t>(options_.max_emitters);
  // The best k so far: a min-heap on the bound (ties: the lower index first out).
  using Scored = std::pair<float, uint32_t>;
  std::vector<Scored> best;
  auto worse = [](const Scored& a, const Scored& b) { return a.first != b.first ? a.first > b.first : a.second > b.second; };
  auto threshold = [&] { return best.size() < k ? floor : std::max(floor, best.front().first); };
  // Nodes by their bound, the largest first.
  std::priority_queue<std::pair<float, uint32_t>> open;
  auto node_bound = [&](const Node& n) {
    const glm::vec3 nearest = glm::clamp(centroid, n.lo, n.hi);
    return Bound(n.strength, glm::length(nearest - centroid) - radius);
  };
  open.push({node_bound(nodes_[0]), 0});
  while (!open.empty()) {
    const auto [bound, index] = open.top();
    open.pop();
    if (bound < threshold()) break;
    const Node& n = nodes_[index];
    if (n.left != 0) {
      open.push({node_bound(nodes_[n.left]), n.left});
      open.push({node_bound(nodes_[n.right]), n.right});
      continue;
    }
    for (uint32_t i = n.first; i < n.first + n.count; ++i) {
      const Emitter& e = emitters_[i];
      if (e.polygon == polygon) continue;
      const std::span<const glm::vec3> ec(e.corners.data(), static_cast<size_t>(e.n));
      if (!AnyInFront(c, e.centroid, e.normal) || !AnyInFront(ec, centroid, normal)) continue;
      const float gap = glm::length(e.centroid - centroid) - radius - e.radius;
      const float b = std::min(MaxChannel(e.emission), Bound(e.strength, gap));
      if (!(b >= threshold()) || b <= 0.f) continue;
      best.push_back({b, i});
      std::push_heap(best.begin(), best.end(), worse);
      if (best.size() > k) {
        std::pop_heap(best.begin(), best.end(), worse);
        best.pop_back();
      }
    }
  }
  std::sort(best.begin(), best.end(), [](const Scored& a, const Scored& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  for (const Scored& s : best) out.push_back(s.second);
}

uint32_t DirectLight::ClearMask(uint32_t polygon, std::span<const uint32_t> emitters) const {
  if (options_.occluders == nullptr) return 0;
  // Touching allowed to a tenth of the offset that moves the rays' ends:
  // above the corners' rounding, far below what a ray resolves.
  const float tolerance = 0.1f * visibility_.offset();
  uint32_t mask = 0;
  for (size_t i = 0; i < emitters.size() && i < 32; ++i)
    if (ShaftIsClear(*options_.occluders, polygon, emitters_[emitters[i]].polygon, tolerance, Across::kProve))
      mask |= 1u << i;
  return mask;
}

void DirectLight::Gather(uint32_t polygon, std::span<const uint32_t> emitters, std::span<const glm::vec3> points,
                         std::span<glm::vec3> out, uint32_t clear) const {
  const std::array<glm::vec3, 4> corners = scene_.Corners(polygon);
  const glm::dvec3 n(geometry::Normal({corners.data(), static_cast<size_t>(scene_.VertexCount(polygon))}));
  // A penumbra (some of the first rays blocked, some not) is sampled again
  // with kPenumbraFactor times the rays, a fresh stratified set: 4 rays
  // alone give a partly hidden light in steps of a quarter.
  constexpr size_t kPenumbraFactor = 4;
  const size_t rays = static_cast<size_t>(std::max(options_.rays, 1));
  std::vector<glm::vec3> targets(rays * kPenumbraFactor);
  std::vector<Segment> segments(rays * kPenumbraFactor);
  std::vector<uint8_t> visible(rays * kPenumbraFactor);
  uint64_t tested = 0;
  auto visible_fraction = [&](glm::vec3 x, const Emitter& e, size_t count, uint64_t seed) {
    const std::span<const glm::vec3> ec(e.corners.data(), static_cast<size_t>(e.n));
    const std::span<glm::vec3> t(targets.data(), count);
    transport::StratifiedPoints(ec, seed, t);
    for (size_t r = 0; r < count; ++r) segments[r] = {x, t[r]};
    visibility_.TestSegmentsSerial({segments.data(), count}, {visible.data(), count});
    tested += count;
    size_t seen = 0;
    for (size_t r = 0; r < count; ++r) seen += visible[r];
    return std::pair{seen, count};
  };
  for (size_t k = 0; k < points.size(); ++k) {
    glm::vec3 h(0.f);
    const glm::dvec3 x(points[k]);
    for (size_t j = 0; j < emitters.size(); ++j) {
      const Emitter& e = emitters_[emitters[j]];
      const double f = transport::PointToPolygonFormFactor(x, n, {e.corners.data(), static_cast<size_t>(e.n)});
      if (!(f > 0.0)) continue;
      if (j < 32 && (clear >> j & 1u) != 0) {  // every ray would pass: seen = count = rays, as below
        const double all = static_cast<double>(rays);
        h += static_cast<float>(f * all / all) * e.emission;
        continue;
      }
      const uint64_t seed = PointSeed(options_.seed, points[k], e.polygon);
      auto [seen, count] = visible_fraction(points[k], e, rays, seed);
      if (seen > 0 && seen < count) std::tie(seen, count) = visible_fraction(points[k], e, rays * kPenumbraFactor, seed + 1);
      h += static_cast<float>(f * static_cast<double>(seen) / static_cast<double>(count)) * e.emission;
    }
    out[k] = h;
  }
  rays_.fetch_add(tested, std::memory_order_relaxed);
}

}  // namespace hrad
