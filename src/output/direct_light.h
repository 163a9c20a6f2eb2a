// DirectLight: the emitters' light gathered again at points of the lit
// scene, a final gather of direct light for the output.
//
// A solve's leaves are constant elements. A leaf that a shadow edge or a
// light's falloff crosses holds its average, and a lit scene's vertex was
// the mean of the leaves around it. Direct light is where radiosity varies
// fastest (shadows, the floor under a light, a box's foot), and at a point
// it can be computed exactly but for visibility: the emitter's point form
// factor (Lambert's contour formula, transport/form_factor.h) times the
// fraction of `rays` segments to stratified points on the emitter that
// nothing blocks (where some of them are blocked and some not, a penumbra,
// of four times as many, drawn afresh). The lit scene writer (lit_scene_writer.h) uses it to give
// each vertex its own direct light in place of the part of it that the
// leaves averaged; the leaves keep their means.
//
// Which emitters: those that can reach the receiver (each has a corner in
// front of the other's plane), ranked by a bound on the irradiance they
// can bring, E x min(1, A / (pi d^2)) with d the gap between the two
// bounding spheres; at most `max_emitters` of them whose bound is at least
// `cutoff` x the receiver's scale (its mean irradiance). Four: eight cost
// SH's output 1.75x the time (6.5 s against 3.7 s, at 4 rays) for p95 0.442
// against 0.443; two made one SH room's RMS 1.22 against 0.84 (its four
// panels). Eight rays: four speckle a picture's penumbrae, sixteen cost SH's
// output 10 s against 5.5 s for the Cornell box's p95 0.244 against 0.245. The rest, far or
// dim, stay in the leaves' means, where they vary slowly. A k-d tree over
// the emitters finds them without looking at every one (a hall has
// thousands of ceiling panels).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "hrad/scene.h"
#include "visibility/visibility.h"

namespace hrad {

struct DirectLightOptions {
  int rays = 8;              // visibility segments per (point, emitter)
  int max_emitters = 4;      // per receiving polygon, the strongest bounds
  double cutoff = 1e-2;      // an emitter's bound against the receiver's scale
  uint64_t seed = 1;
  // The lit scene's vertices also darken where something nearer than their
  // leaf's size shadows them from far surfaces (output/local_openness.h;
  // lit_scene_writer.cpp, FarShadows), where the solution keeps its near
  // field (Solution::KeepsNearField: then the light of near surfaces is
  // gathered apart).
  bool far_shadows = true;
  // Clusters over the same scene's polygons (a Hierarchy built on it, its
  // clusters kept), for ClearMask's proofs; null: every ray is cast.
  const class Hierarchy* occluders = nullptr;
};

class DirectLight {
 public:
  // REQUIRES: scene and visibility outlive this object.
  DirectLight(const Scene& scene, const Visibility& visibility, const DirectLightOptions& options = {});
  DirectLight(const DirectLight&) = delete;
  DirectLight& operator=(const DirectLight&) = delete;

  size_t emitter_count() const { return emitters_.size(); }

  // The emitters (indices into this object's list, strongest bound first)
  // that matter to `polygon`, whose irradiance scale (W/m^2) is `scale`.
  // Thread-safe.
  void Select(uint32_t polygon, float scale, std::vector<uint32_t>& out) const;

  // Which of `emitters` (bit i for emitters[i], at most 32) nothing can
  // hide from any point of `polygon`: no polygon but the two enters the
  // hull of their corners (transport/clear_shaft.h). Their rays would all
  // pass; Gather casts none for them. 0 without DirectLightOptions::occluders.
  // Thread-safe.
  uint32_t ClearMask(uint32_t polygon, std::span<const uint32_t> emitters) const;

  // Direct irradiance (W/m^2, RGB) at `points` of `polygon` from
  // `emitters`. Serial and thread-safe; deterministic (a point's rays are
  // seeded by the point and the emitter). `clear`: ClearMask's answer for
  // them (or less). REQUIRES: out.size() == points.size().
  void Gather(uint32_t polygon, std::span<const uint32_t> emitters, std::span<const glm::vec3> points,
              std::span<glm::vec3> out, uint32_t clear = 0) const;

  // Segments tested so far, by every thread (with those of the lit scene's
  // far shadows, counted here by the writer: AddRays).
  uint64_t rays() const { return rays_.load(std::memory_order_relaxed); }
  void AddRays(uint64_t n) const { rays_.fetch_add(n, std::memory_order_relaxed); }
  const Visibility& visibility() const { return visibility_; }
  bool far_shadows() const { return options_.far_shadows; }

 private:
  struct Emitter {
    uint32_t polygon;
    int n;
    std::array<glm::vec3, 4> corners;
    glm::vec3 centroid, normal, emission;
    float radius, area, strength;  // strength: max channel of E x A
  };
  // A k-d tree node over emitters_[first, first + count): its bounds
  // (centroids grown by the largest radius) and the largest strength.
  struct Node {
    glm::vec3 lo, hi;
    float strength;
    uint32_t first, count;
    uint32_t left = 0, right = 0;  // children (0: a leaf)
  };
  uint32_t BuildTree(uint32_t first, uint32_t count);

  const Scene& scene_;
  const Visibility& visibility_;
  DirectLightOptions options_;
  std::vector<Emitter> emitters_;
  std::vector<Node> nodes_;
  mutable std::atomic<uint64_t> rays_{0};
};

}  // namespace hrad
