// Visibility: an Embree scene over the input polygons and batched queries.
//
// Only positions and indices go to Embree, as quad geometry (triangles are
// quads with a repeated last vertex, which Embree intersects as one
// triangle), RTC_SCENE_FLAG_COMPACT | ROBUST, RTC_BUILD_QUALITY_MEDIUM: the
// smallest BVH Embree 3 builds (~41 bytes a polygon on the CH hall; the
// variants measured are in doc/visibility.md). Embree reads 16 bytes from a
// vertex's start, 4 past a glm::vec3. When the positions' allocation extends
// past the last vertex, geometry 0 shares the Scene's positions and indices
// for all polygons (primitive i is polygon i). Otherwise (a loaded scene,
// shrunk to fit) geometry 0 shares them for the polygons before the first
// one using the last vertex, without that vertex, and geometry 1 holds
// copies of the remaining polygons (primitive i is polygon first + i) and of
// their vertices; when that tail is over an eighth of the polygons, all
// positions are copied instead. So the visibility structure costs the BVH
// and at most one copy of positions; bytes() counts all of it.
//
// Occlusion between surface points is asked for segments. A segment's ends
// lie on surfaces, so each end is moved inward along the segment by
// offset() = relative_offset * (scene bounding-box diagonal), but never by more
// than kMaxEndFraction of the segment's length: a ray leaving a polygon does
// not hit the polygon itself or a neighbour sharing its edge, and a short
// segment keeps most of its length. A segment no longer than offset() is
// visible (its ends are one point at the resolution the offset sets).
// Segments with a non-finite coordinate are reported as occluded and counted;
// they never reach Embree.
// Limitation: the offset is along the segment, so an end that leaves its
// polygon at a grazing angle a rises only offset * sin(a) off the plane. With
// a off-axis plane and a under ~1e-2 rad this is below the float rounding of
// the point itself, and the segment can be reported blocked by the polygon it
// starts on (its form-factor weight, ~sin(a), is small). Rays exactly through
// a vertex shared by several polygons can, rarely, pass between them
// (Embree's robust test is watertight along edges, not exactly at vertices).
//
// Results are deterministic: each query's answer depends only on the query,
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
  // With VisibilityOptions::hits_by_side: which side of a polygon counts as
  // a hit (ignored otherwise).
  enum class Side : uint8_t { kAny, kFront, kBack };
  Side side = Side::kAny;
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
  // RTC_SCENE_FLAG_COMPACT: leaves index the vertex buffer (~41 bytes per
  // polygon on the CH hall) instead of holding vertex copies (~84), at about
  // half the incoherent occlusion rays/s (doc/visibility.md).
  bool compact = true;
  // Intersect honours Ray::side: a ray of Side::kFront hits only a
  // polygon's front, the side its normal points to (the ray travelling
  // against the normal), kBack only its back. Of two back-to-back
  // coincident polygons (a two-sided surface) that is one, where a plain
  // closest hit picks either. For locating points on surfaces (hrad
  // compare); occlusion tests are unchanged.
  bool hits_by_side = false;
  ThreadPool* pool = nullptr;    // null: ThreadPool::Default()
  // BVH build progress (may be null): Update(done) with done in
  // [0, kBuildProgressSteps], from Embree's build threads.
  Progress* progress = nullptr;
};

class Visibility {
 public:
  // Cap on each end's offset, as a fraction of the segment's length.
  static constexpr float kMaxEndFraction = 1e-2f;
  static constexpr uint64_t kBuildProgressSteps = 1000;

  // Builds the BVH. The Scene's polygons (and maybe positions, see above) are
  // shared, not copied: REQUIRES the Scene outlives the Visibility and its
  // positions and polygons are not changed meanwhile.
  // Errors: a non-finite coordinate or a vertex index out of range
  // (kInvalidInput; validate first), an Embree device or build failure
  // (kInternal, with Embree's message).
  static Expected<std::unique_ptr<Visibility>> Build(const Scene& scene, const VisibilityOptions& options = {});
  virtual ~Visibility() = default;

  // visible[i] = 1 if nothing blocks segments[i], else 0.
  // REQUIRES: visible.size() == segments.size(). Multi-threaded over the pool;
  // not to be called from inside a ParallelFor on that pool (use the serial form).
  virtual void TestSegments(std::span<const Segment> segments, std::span<uint8_t> visible) const = 0;
  // The same on the calling thread only (for callers that parallelise themselves).
  virtual void TestSegmentsSerial(std::span<const Segment> segments, std::span<uint8_t> visible) const = 0;

  // Closest hits with t in [0, tmax], multi-threaded. A ray with a non-finite
  // origin or direction, or a NaN tmax, gets no hit and is counted.
  // REQUIRES: hits.size() == rays.size().
  virtual void Intersect(std::span<const Ray> rays, std::span<Hit> hits) const = 0;
  // The same on the calling thread only (for callers that parallelise themselves).
  virtual void IntersectSerial(std::span<const Ray> rays, std::span<Hit> hits) const = 0;

  // The absolute offset applied to segment ends (metres).
  virtual float offset() const = 0;
  // Queries with non-finite input seen so far (reported as occluded / no hit).
  virtual uint64_t nonfinite_queries() const = 0;
  // Bytes Embree holds after the build (BVH and any copied buffers), from
  // its memory monitor (rtcSetDeviceMemoryMonitorFunction). Shared buffers
  // are the Scene's and not counted; the build's temporary peak is not kept.
  virtual size_t bytes() const = 0;
  // Whether the positions are shared with the Scene (else all copied; a
  // shared Visibility may still copy a short tail, see above).
  virtual bool shares_positions() const = 0;
};

}  // namespace hrad
