#include "reference/path_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "util/check.h"
#include "util/parallel.h"
#include "util/random.h"
#include "util/max_channel.h"

namespace hrad {
namespace {

// Continuation rays start this fraction of the scene's bounding-box diagonal
// above the surface: the same scale as Visibility's segment offset, enough to
// clear float rounding of the hit point and not to skip thin geometry.
constexpr float kRelativeRayOffset = 1e-5f;
// Russian roulette starts at this bounce: the first bounces carry most of the
// energy, and terminating them early only adds variance.
constexpr int kRouletteStartBounce = 3;
constexpr float kMinSurvival = 0.05f, kMaxSurvival = 0.95f;

// Orthonormal basis around unit n (Duff et al. 2017, branchless).
void Basis(glm::vec3 n, glm::vec3& t, glm::vec3& b) {
  const float sign = std::copysign(1.f, n.z);
  const float a = -1.f / (sign + n.z);
  const float c = n.x * n.y * a;
  t = {1.f + sign * n.x * n.x * a, sign * c, -sign * n.x};
  b = {c, sign + n.y * n.y * a, -n.y};
}

glm::vec3 CosineDirection(glm::vec3 n, Rng& rng) {
  const float u1 = rng.Uniform(), u2 = rng.Uniform();
  const float r = std::sqrt(u1);
  const float phi = 2.f * std::numbers::pi_v<float> * u2;
  glm::vec3 t, b;
  Basis(n, t, b);
  return glm::normalize(t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + n * std::sqrt(1.f - u1));
}

// The Rng stream of a point: distinct for every (polygon, index) pair with
// index < 2^32.
uint64_t PointStream(uint32_t polygon, uint64_t point_index) {
  return (static_cast<uint64_t>(polygon) << 32) ^ point_index;
}

}  // namespace

ReferenceTracer::ReferenceTracer(const Scene& scene, const Visibility& visibility)
    : scene_(scene), visibility_(visibility) {
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : scene.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  ray_offset_ = scene.positions.empty() ? 0.f : kRelativeRayOffset * glm::length(hi - lo);

  normals_.resize(scene.polygon_count());
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    const auto& idx = scene.polygons[p];
    const int n = scene.VertexCount(p);
    std::array<glm::vec3, 4> c{};
    for (int i = 0; i < n; ++i) c[static_cast<size_t>(i)] = scene.positions[idx[static_cast<size_t>(i)]];
    normals_[p] = geometry::Normal(std::span<const glm::vec3>(c.data(), static_cast<size_t>(n)));

    const Material& m = scene.MaterialOf(p);
    if (!m.IsEmitter()) continue;
    const double e = static_cast<double>(m.emission.x) + static_cast<double>(m.emission.y) +
                     static_cast<double>(m.emission.z);
    // A quad is sampled as its two triangles (v0 v1 v2) and (v0 v2 v3), each
    // weighted by its own area, which is uniform over the quad.
    for (int tri = 0; tri + 2 < n; ++tri) {
      EmitterTriangle t{static_cast<uint32_t>(p), {c[0], c[static_cast<size_t>(tri + 1)], c[static_cast<size_t>(tri + 2)]}};
      const double area = geometry::Area(t.corners);
      if (!(area > 0.0)) continue;
      total_power_ += e * area;
      emitters_.push_back(t);
      emitter_cdf_.push_back(total_power_);
    }
  }
}

glm::dvec3 ReferenceTracer::SampleEmitters(glm::vec3 x, glm::vec3 n, bool mis, Rng& rng) const {
  const double u = rng.UniformDouble() * total_power_;
  const size_t k = std::min(emitters_.size() - 1,
                            static_cast<size_t>(std::upper_bound(emitter_cdf_.begin(), emitter_cdf_.end(), u) -
                                                emitter_cdf_.begin()));
  const EmitterTriangle& tri = emitters_[k];
  const float su = std::sqrt(rng.Uniform());
  const float b1 = 1.f - su, b2 = rng.Uniform() * su;
  const glm::vec3 y = tri.corners[0] * (1.f - b1 - b2) + tri.corners[1] * b1 + tri.corners[2] * b2;

  const glm::vec3 d = y - x;
  const float r2 = glm::dot(d, d);
  if (!(r2 > 0.f)) return glm::dvec3(0.0);
  const float inv_r = 1.f / std::sqrt(r2);
  const float cos_x = glm::dot(n, d) * inv_r;
  const float cos_y = -glm::dot(normals_[tri.polygon], d) * inv_r;  // > 0: x sees the front side
  if (cos_x <= 0.f || cos_y <= 0.f) return glm::dvec3(0.0);

  const Segment seg{x, y};
  uint8_t visible = 0;
  visibility_.TestSegmentsSerial(std::span<const Segment>(&seg, 1), std::span<uint8_t>(&visible, 1));
  if (!visible) return glm::dvec3(0.0);

  // (E / pi) * G / pdf_area, times the MIS weight when enabled.
  const glm::vec3 e = scene_.MaterialOf(tri.polygon).emission;
  const double pdf_area = EmitterAreaPdf(tri.polygon);
  const double g = static_cast<double>(cos_x) * static_cast<double>(cos_y) / static_cast<double>(r2);
  double weight = 1.0;
  if (mis) {
    const double pdf_light = pdf_area * static_cast<double>(r2) / static_cast<double>(cos_y);
    const double pdf_bsdf = static_cast<double>(cos_x) / std::numbers::pi;
    weight = pdf_light / (pdf_light + pdf_bsdf);
  }
  return glm::dvec3(e) * (g * weight / (std::numbers::pi * pdf_area));
}

double ReferenceTracer::EmitterAreaPdf(uint32_t polygon) const {
  // Power-proportional choice of a triangle, then uniform on it.
  const glm::vec3 e = scene_.MaterialOf(polygon).emission;
  const double e_sum = static_cast<double>(e.x) + static_cast<double>(e.y) + static_cast<double>(e.z);
  return e_sum / total_power_;
}

RadiosityEstimate ReferenceTracer::Estimate(uint32_t polygon, glm::vec3 point, uint64_t point_index,
                                            const ReferenceOptions& options) const {
  HRAD_CHECK(polygon < scene_.polygon_count());
  HRAD_CHECK(options.paths_per_point >= 1);
  Rng rng(options.seed, PointStream(polygon, point_index));
  const Material& material = scene_.MaterialOf(polygon);
  const glm::vec3 n0 = normals_[polygon];
  const bool has_emitters = !emitters_.empty();

  glm::dvec3 sum(0.0), sum_sq(0.0);
  for (int path = 0; path < options.paths_per_point; ++path) {
    glm::dvec3 h(0.0);
    glm::vec3 throughput(1.f);
    glm::vec3 x = point, n = n0;
    for (int bounce = 0;; ++bounce) {
      if (has_emitters) h += glm::dvec3(throughput) * SampleEmitters(x, n, options.multiple_importance, rng);
      if (bounce >= options.max_bounces) break;

      const glm::vec3 dir = CosineDirection(n, rng);
      const Ray ray{x + n * ray_offset_, dir};
      Hit hit;
      visibility_.IntersectSerial(std::span<const Ray>(&ray, 1), std::span<Hit>(&hit, 1));
      if (!hit.hit()) break;
      if (!(glm::dot(normals_[hit.polygon], dir) < 0.f)) {
        // A back face. Of two back-to-back coincident polygons (a two-sided
        // surface) the closest hit is either: with a visibility built
        // VisibilityOptions::hits_by_side, look for a front face at that
        // same distance, and take it.
        const Ray front{ray.origin, ray.direction, hit.t * (1.f + 1e-5f) + ray_offset_, Ray::Side::kFront};
        Hit twin;
        visibility_.IntersectSerial(std::span<const Ray>(&front, 1), std::span<Hit>(&twin, 1));
        if (twin.hit() && glm::dot(normals_[twin.polygon], dir) < 0.f) hit = twin;
      }
      const glm::vec3 ny = normals_[hit.polygon];
      if (!(glm::dot(ny, dir) < 0.f)) break;  // back face (or degenerate): one-sided, no light

      const Material& hit_material = scene_.MaterialOf(hit.polygon);
      if (options.multiple_importance && has_emitters && hit_material.IsEmitter()) {
        // The emitter's exitance E seen by this cosine-sampled ray (pi * L_e
        // over the pdf cos / pi), with the balance-heuristic weight that
        // complements next-event estimation's.
        const double cos_y = -static_cast<double>(glm::dot(ny, dir));
        const double t = static_cast<double>(hit.t);
        const double pdf_light = EmitterAreaPdf(hit.polygon) * t * t / cos_y;
        const double pdf_bsdf = static_cast<double>(glm::dot(n, dir)) / std::numbers::pi;
        h += glm::dvec3(throughput) * glm::dvec3(hit_material.emission) * (pdf_bsdf / (pdf_bsdf + pdf_light));
      }
      const glm::vec3 rho = hit_material.reflectance;
      throughput *= rho;
      if (!(MaxChannel(throughput) > 0.f)) break;
      if (bounce + 1 >= kRouletteStartBounce) {
        const float q = std::clamp(MaxChannel(rho), kMinSurvival, kMaxSurvival);
        if (rng.Uniform() >= q) break;
        throughput /= q;
      }
      x = ray.origin + dir * hit.t;
      n = ny;
    }
    const glm::dvec3 b = glm::dvec3(material.emission) + glm::dvec3(material.reflectance) * h;
    sum += b;
    sum_sq += b * b;
  }

  const double count = static_cast<double>(options.paths_per_point);
  const glm::dvec3 mean = sum / count;
  glm::dvec3 se(std::numeric_limits<double>::infinity());
  if (options.paths_per_point > 1) {
    const glm::dvec3 var = glm::max(glm::dvec3(0.0), (sum_sq - sum * mean) / (count - 1.0));
    se = glm::sqrt(var / count);
  }
  return {glm::vec3(mean), glm::vec3(se)};
}

std::vector<RadiosityEstimate> ReferenceTracer::EstimateBatch(std::span<const ReferencePoint> points,
                                                              const ReferenceOptions& options,
                                                              ThreadPool* pool) const {
  std::vector<RadiosityEstimate> out(points.size());
  ThreadPool& p = pool ? *pool : ThreadPool::Default();
  p.ParallelFor(points.size(), 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) out[i] = Estimate(points[i].polygon, points[i].point, i, options);
  });
  return out;
}

RadiosityEstimate EstimateRadiosity(const Scene& scene, const Visibility& visibility, uint32_t polygon,
                                    glm::vec3 point, const ReferenceOptions& options, uint64_t point_index) {
  return ReferenceTracer(scene, visibility).Estimate(polygon, point, point_index, options);
}

std::vector<RadiosityEstimate> EstimateRadiosityBatch(const Scene& scene, const Visibility& visibility,
                                                      std::span<const ReferencePoint> points,
                                                      const ReferenceOptions& options, ThreadPool* pool) {
  return ReferenceTracer(scene, visibility).EstimateBatch(points, options, pool);
}

}  // namespace hrad
