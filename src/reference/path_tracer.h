// An independent Monte Carlo reference for radiosity: B(x) = E(x) + rho(x) H(x)
// at points of the input scene, with the irradiance H estimated by path
// tracing the diffuse scene. It uses only the Scene and Visibility (no
// hierarchy, links or form factors), so it can check the solver without
// sharing its approximations or its bugs.
//
// Estimator, per path from x (normal n):
//  - next-event estimation at every vertex: an emitter polygon is chosen with
//    probability proportional to its power (E summed over channels, times
//    area), a point y uniform on it, and a shadow segment x-y tested; only the
//    emitter's front side emits, with radiance E / pi;
//  - the path continues in a cosine-weighted direction; with that pdf the
//    throughput is multiplied by the reflectance of the surface hit. Emission
//    found by these rays is either not counted (NEE alone) or counted with a
//    multiple-importance weight that complements NEE's
//    (ReferenceOptions::multiple_importance); either way nothing is counted
//    twice;
//  - a hit on a back face, a miss, or max_bounces ends the path (surfaces are
//    one-sided, as in the Scene);
//  - Russian roulette from the third bounce on, surviving with
//    clamp(max reflectance channel, 0.05, 0.95).
// Apart from the max_bounces cap (relative bias ~ rho^max_bounces) the
// estimate is unbiased.
//
// Determinism: a point's result depends only on (options, polygon, point
// index, the point), never on threads or on the other points of a batch.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "hrad/scene.h"
#include "visibility/visibility.h"

namespace hrad {

class Rng;
class ThreadPool;

struct ReferenceOptions {
  int paths_per_point = 256;  // >= 2 for a standard error
  uint64_t seed = 1;
  int max_bounces = 256;      // indirect bounces after the first vertex
  // Weight next-event estimation and emitters hit by the cosine-sampled rays
  // with the balance heuristic (Veach 1997) instead of counting next-event
  // estimation alone. Both are unbiased; next-event estimation alone has
  // unbounded variance wherever a path vertex lands near an emitter (the
  // G / pdf ~ 1 / r^2 of area sampling: in the furnace, every vertex near a
  // cube edge), measured at 5-40% standard error with 4096 paths in the
  // rho = 0.8 furnace, against 1% required. With the weights each sample is
  // bounded by E.
  bool multiple_importance = true;
};

struct RadiosityEstimate {
  glm::vec3 mean{0.f};            // B = E + rho * H, W/m^2 per channel
  glm::vec3 standard_error{0.f};  // of the mean, from the per-path sample variance
};

struct ReferencePoint {
  uint32_t polygon = 0;
  glm::vec3 point{0.f};  // on the polygon; estimated on its front side
};

// Holds the per-polygon data the estimator needs (normals, emitter power
// table); build once and query many points.
// REQUIRES: `scene` is validated, `visibility` was built over it, and both
// outlive the tracer unchanged. Built with VisibilityOptions::hits_by_side,
// a path that meets two back-to-back coincident polygons (a two-sided
// surface) goes on from the one facing it; without, from either (the
// other, a back face, ends it).
class ReferenceTracer {
 public:
  ReferenceTracer(const Scene& scene, const Visibility& visibility);

  RadiosityEstimate Estimate(uint32_t polygon, glm::vec3 point, uint64_t point_index,
                             const ReferenceOptions& options) const;

  // Point i is estimated as Estimate(points[i].polygon, points[i].point, i),
  // in parallel over `pool` (null: ThreadPool::Default()). Rays are traced
  // one at a time on the worker threads, so the pool may be the Visibility's.
  std::vector<RadiosityEstimate> EstimateBatch(std::span<const ReferencePoint> points,
                                               const ReferenceOptions& options,
                                               ThreadPool* pool = nullptr) const;

 private:
  struct EmitterTriangle {
    uint32_t polygon;
    std::array<glm::vec3, 3> corners;
  };
  // Irradiance at x (normal n) from one emitter sample, divided by its pdf.
  // With `mis`, weighted against cosine sampling by the balance heuristic.
  glm::dvec3 SampleEmitters(glm::vec3 x, glm::vec3 n, bool mis, Rng& rng) const;
  // Density per unit area of an emitter sample on `polygon` (an emitter).
  double EmitterAreaPdf(uint32_t polygon) const;

  const Scene& scene_;
  const Visibility& visibility_;
  std::vector<glm::vec3> normals_;
  std::vector<EmitterTriangle> emitters_;
  std::vector<double> emitter_cdf_;  // running sum of triangle power
  double total_power_ = 0.0;         // channel-summed E times area, all emitters
  float ray_offset_ = 0.f;           // start of continuation rays above the surface
};

// One point, with a tracer built for the call (for a few points; use
// ReferenceTracer to amortise the set-up).
RadiosityEstimate EstimateRadiosity(const Scene& scene, const Visibility& visibility, uint32_t polygon,
                                    glm::vec3 point, const ReferenceOptions& options,
                                    uint64_t point_index = 0);

std::vector<RadiosityEstimate> EstimateRadiosityBatch(const Scene& scene, const Visibility& visibility,
                                                      std::span<const ReferencePoint> points,
                                                      const ReferenceOptions& options,
                                                      ThreadPool* pool = nullptr);

}  // namespace hrad
