// Visibility: an Embree scene over the input polygons and batched queries.
//
// Only positions and indices go to Embree (quads as Embree quads, triangles
// as quads with a repeated last vertex), in shared buffers where possible, so
// the visibility structure costs little beyond the BVH itself.
//
// Occlusion between surface points is asked for segments. A segment's ends
// lie on surfaces, so each end is moved inward along the segment by an offset
// scaled to the scene's extent (and never more than a small fraction of the
// segment): a ray leaving a polygon does not hit the polygon itself or a
// neighbour sharing its edge. Segments with a non-finite coordinate are
// reported as occluded and counted; they never reach Embree.
//
// Results are deterministic: each query's answer depends only on the segment,
// not on batching or threads.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <span>

#include <glm/vec3.hpp>

#include "hrad/scene.h"
#include "hrad/status.h"

namespace hrad {

class ThreadPool;
class Progress;

struct Segment {
  glm::vec3 from;
  glm::vec3 to;
};

struct Ray {
  glm::vec3 origin;
  glm::vec3 direction;  // need not be normalised
  float tmax = INFINITY;
};

struct Hit {
  float t = INFINITY;             // distance along the ray in units of |direction|
  uint32_t polygon = UINT32_MAX;  // UINT32_MAX: no hit
  float u = 0.f, v = 0.f;         // Embree's quad/triangle barycentrics
  bool hit() const { return polygon != UINT32_MAX; }
};

struct VisibilityOptions {
  // Offset of segment ends, as a fraction of the scene's bounding-box diagonal.
  float relative_offset = 1e-5f;
  ThreadPool* pool = nullptr;  // null: ThreadPool::Default()
  Progress* progress = nullptr;  // BVH build progress (may be null)
};

class Visibility {
 public:
  // Builds the BVH. Errors: Embree device or build failure (kInternal), a
  // scene with non-finite coordinates (kInvalidInput; validate first).
  static Expected<std::unique_ptr<Visibility>> Build(const Scene& scene, const VisibilityOptions& options = {});
  virtual ~Visibility() = default;

  // visible[i] = 1 if nothing blocks segments[i], else 0.
  // REQUIRES: visible.size() == segments.size(). Multi-threaded over the pool.
  virtual void TestSegments(std::span<const Segment> segments, std::span<uint8_t> visible) const = 0;
  // The same on the calling thread only (for callers that parallelise themselves).
  virtual void TestSegmentsSerial(std::span<const Segment> segments, std::span<uint8_t> visible) const = 0;

  // Closest hits, multi-threaded. REQUIRES: hits.size() == rays.size().
  virtual void Intersect(std::span<const Ray> rays, std::span<Hit> hits) const = 0;

  // The absolute offset applied to segment ends (metres).
  virtual float offset() const = 0;
  // Queries with non-finite input seen so far (reported as occluded / no hit).
  virtual uint64_t nonfinite_queries() const = 0;
  // Bytes of the BVH and buffers, as reported by Embree's memory monitor.
  virtual size_t bytes() const = 0;
};

}  // namespace hrad
