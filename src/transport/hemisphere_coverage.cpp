#include "transport/hemisphere_coverage.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>

#include "geometry/cosine_direction.h"
#include "util/random.h"

namespace hrad {
namespace {

// Cast `count` rays from element `e`, directions stratified on a side x side
// grid when count is side^2 (else jittered by index), starting with stream
// `stream` of the element's generator; returns how many land on a front.
uint32_t FrontHits(const Hierarchy& h, const Visibility& visibility, uint32_t e, uint32_t count, uint64_t stream,
                   std::vector<Ray>& rays, std::vector<Hit>& hits) {
  std::array<glm::vec3, 4> c;
  const int corners = h.Corners(e, c);
  const glm::vec3 n = h.Normal(e);
  const geometry::TangentFrame frame = geometry::FrameAbout(n);
  const float offset = visibility.offset();
  uint32_t side = static_cast<uint32_t>(std::lround(std::sqrt(static_cast<double>(count))));
  if (side * side != count) side = 0;
  Rng rng(h.PlaceKey(e), stream);
  rays.clear();
  for (uint32_t i = 0; i < count; ++i) {
    float u = rng.Uniform(), v = rng.Uniform();
    glm::vec3 p;
    if (corners == 4) {
      p = (1.f - u) * (1.f - v) * c[0] + u * (1.f - v) * c[1] + u * v * c[2] + (1.f - u) * v * c[3];
    } else {
      if (u + v > 1.f) u = 1.f - u, v = 1.f - v;
      p = c[0] + u * (c[1] - c[0]) + v * (c[2] - c[0]);
    }
    float r1 = rng.Uniform(), r2 = rng.Uniform();
    if (side > 0) {
      r1 = (static_cast<float>(i / side) + r1) / static_cast<float>(side);
      r2 = (static_cast<float>(i % side) + r2) / static_cast<float>(side);
    }
    rays.push_back({p + offset * n, geometry::CosineDirection(n, frame, r1, r2)});
  }
  hits.resize(rays.size());
  visibility.IntersectSerial(rays, hits);
  uint32_t front = 0;
  for (size_t i = 0; i < rays.size(); ++i)  // element q < polygon_count() is polygon q
    if (hits[i].hit() && glm::dot(h.Normal(hits[i].polygon), rays[i].direction) < 0.f) ++front;
  return front;
}

}  // namespace

uint64_t EstimateCoverage(const Hierarchy& hierarchy, const Visibility& visibility,
                          std::span<const uint32_t> elements, std::span<float> coverage, ThreadPool& pool,
                          const CoverageOptions& options) {
  std::atomic<uint64_t> rays_cast{0};
  pool.ParallelFor(elements.size(), 64, [&](size_t begin, size_t end) {
    std::vector<Ray> rays;
    std::vector<Hit> hits;
    uint64_t cast = 0;
    for (size_t i = begin; i < end; ++i) {
      const uint32_t e = elements[i];
      uint32_t front = FrontHits(hierarchy, visibility, e, options.first_rays, 0, rays, hits);
      uint32_t total = options.first_rays;
      cast += options.first_rays;
      if (front < total && options.more_rays > 0) {
        front += FrontHits(hierarchy, visibility, e, options.more_rays, 1, rays, hits);
        total += options.more_rays;
        cast += options.more_rays;
      }
      coverage[i] = total > 0 ? static_cast<float>(front) / static_cast<float>(total) : 1.f;
    }
    rays_cast += cast;
  });
  return rays_cast.load();
}

}  // namespace hrad
