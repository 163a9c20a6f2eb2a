// Transfer coefficients between two nodes of the hierarchy, with visibility,
// and the quantities the refinement oracle needs.
//
// Clusters follow Sillion's isotropic model (Sillion 1995, "A unified
// hierarchical algorithm for global illumination with scattering volumes
// and object clusters"): a cluster of total area A emits and receives as if
// its projected area were A/4 in every direction (the mean projected area of
// randomly oriented one-sided surfaces). We chose it over Smits et al. 1994's
// alpha-links because it needs no per-link bounds of the cluster's contents
// and costs the same for a cluster of one polygon and of a million; the
// orientation that it discards on the receiving side is restored when the
// irradiance is pushed down, using each surface's own cosine.
//
// Surface-to-surface links use transport::FormFactor (each polygon clipped
// to the other's front: the exact Lambert contour kernel under a fixed Gauss
// rule graded by the gap, the double contour integral where the patches
// touch or nearly touch, the point-to-disk estimate far away).
#pragma once

#include <array>
#include <cstdint>

#include <glm/geometric.hpp>

#include "hierarchy/hierarchy.h"
#include "transport/form_factor.h"
#include "transport/link.h"
#include "visibility/visibility.h"

namespace hrad {

// The form factor a link takes: FormFactorOptions' own defaults but for the
// adaptive quadrature's relative tolerance, 3e-3 instead of 1e-3 (since the
// near field is the contour integral, only FormFactor's fall-back for
// polygons of many corners uses it). Why, when it was the near field: the
// quadrature of surfaces that touch or nearly touch was 94% of the kernel
// evaluations of a default solve of the SH hall; at 3e-3 the solve took
// 8% less time (26.2 -> 24.2 s) for the same error against the reference
// (RMS 0.2416, mean -3.31%, both); on the near-contact pairs of bench/quadrature_accuracy
// the power error is 1.0e-3 against 5e-4 at 1e-3, 4 pairs of 5,930 off by
// more than 3% against 2. 1e-2 was faster still but let 22 pairs go more
// than 3% wrong, up to 29% (doc/solver.md, "The near-field quadrature").
inline transport::FormFactorOptions LinkFormFactorOptions() {
  transport::FormFactorOptions o;
  o.rel_tol = 3e-3;
  return o;
}

struct TransferOptions {
  int visibility_samples = 4;  // N segment samples per link; 0: no occlusion test
  uint64_t seed = 1;
  transport::FormFactorOptions form_factor = LinkFormFactorOptions();
  // Fill Transfer::variation for surface pairs (five point-kernel
  // evaluations each); only the receiver-relative oracle reads it.
  bool compute_variation = false;
};

// The area a node exchanges light with, towards `other`: a surface's area
// (its cosine is in the kernel), a cluster's projected area towards the
// other's centre (Hierarchy::ProjectedArea). Links are reciprocal in it:
// EffectiveArea(a, b) K_ab = EffectiveArea(b, a) K_ba.
inline float EffectiveArea(const Hierarchy& h, NodeId node, NodeId other) {
  if (!node.is_cluster()) return h.NodeArea(node);
  if (!h.directional_clusters()) return 0.25f * h.NodeArea(node);  // no direction to find (hot in the gathers)
  const glm::vec3 d = h.Center(other) - h.Center(node);
  const float len = glm::length(d);
  if (!(len > 0.f)) return 0.25f * h.NodeArea(node);
  return h.ProjectedArea(node.index(), d / len);
}

// K_ba from K_ab by reciprocity (0 where b takes no light from a's way).
inline float ReverseCoefficient(const Hierarchy& h, float k_ab, NodeId a, NodeId b) {
  const float ab = EffectiveArea(h, b, a);
  return ab > 0.f ? k_ab * EffectiveArea(h, a, b) / ab : 0.f;
}

// The transfer of a link (a, b), seen from `a` gathering from `b`.
struct Transfer {
  float coefficient = 0.f;  // unoccluded * visibility; see Link
  float unoccluded = 0.f;   // see Link::unoccluded; 0: nothing can pass
  float visibility = 1.f;
  // EffectiveArea(a) times the coefficient *without* visibility: the same
  // seen from either end. The BFA oracle of direction a <- b is
  // rho_a * B_b * coupling_area (watts per unit radiosity).
  // Unoccluded on purpose: if the decision to refine depended on the few
  // visibility rays, links whose rays all missed would be dropped while lucky
  // ones were refined and re-estimated, a bias towards shadow (measured: 9%
  // of the Cornell box's direct light lost with one ray per link).
  float coupling_area = 0.f;
  // See Link::variation (visibility included).
  float variation = 0.f;
  // The model is not valid at this distance (the centres nearer than 1.5x
  // the sum of the bounding radii: kClusterSeparation in transfer.cpp; or a
  // cluster straddles a surface's plane): the link must be refined.
  bool must_refine = false;
  uint32_t rays = 0;                // occlusion rays cast
  uint32_t kernel_evaluations = 0;  // point form factors of a surface pair's quadrature (its cost)
  // At a cluster end, which of its first kSeenSamples samples
  // (Hierarchy::Sample) an unblocked visibility ray left from or reached
  // (bit k: sample k): the parts of the cluster that exchange this link's
  // light (0 at a surface end, with no rays cast, or with every ray
  // blocked). What the standard solver does with them: solver/exposed_radiosity.h.
  static constexpr uint32_t kSeenSamples = 8;
  uint8_t receiver_seen = 0, emitter_seen = 0;
};

class TransferEvaluator {
 public:
  TransferEvaluator(const Hierarchy& hierarchy, const Visibility* visibility, const TransferOptions& options)
      : hierarchy_(hierarchy), visibility_(visibility), options_(options) {}

  // The transfer from `emitter` to `receiver`. REQUIRES: receiver != emitter.
  // Surface pairs use the accurate kernel once, for this direction; callers
  // derive the other by reciprocity (see EffectiveArea).
  // Thread-safe (reads the hierarchy, which must not change meanwhile).
  // `shaft_clear`: the caller proved that nothing stands between the two
  // (surface) ends (ShaftIsClear, transport/clear_shaft.h): visibility 1,
  // no ray cast.
  Transfer Evaluate(NodeId receiver, NodeId emitter, bool shaft_clear = false) const;

  // Evaluate() without its occlusion rays: where it would cast them the
  // visibility is left at kDeferredVisibility (no ray counted), for the
  // caller to find with DeferredVisibility() only where it needs it. The
  // value found then is the one Evaluate() gives: rays are seeded by the
  // ends' places, not by when they are cast. Thread-safe.
  static constexpr float kDeferredVisibility = 2.f;
  Transfer EvaluateDeferringVisibility(NodeId receiver, NodeId emitter) const;
  // The visibility Evaluate(receiver, emitter) finds; adds its rays to
  // *rays and, given `seen`, the samples they saw (Transfer::receiver_seen,
  // emitter_seen).
  struct SeenSamples {
    uint8_t receiver = 0, emitter = 0;  // see Transfer::receiver_seen
  };
  float DeferredVisibility(NodeId receiver, NodeId emitter, uint32_t* rays, SeenSamples* seen = nullptr) const {
    return Visibility(receiver, emitter, rays, seen);
  }

  // Whether two elements exchange no light by their planes alone (the
  // same polygon, or transport::FacesAway): Evaluate() would give them a
  // coefficient of exactly 0 at no cost, so a refinement need not make the
  // link. Thread-safe.
  bool FacesAway(uint32_t receiver_element, uint32_t emitter_element) const;

  // Clusters' samples from each thread's ClusterSampleCache of
  // `slots_per_thread` slots (0: drawn every time). The results do not change.
  void UseSampleCache(uint32_t slots_per_thread) { sample_cache_slots_ = slots_per_thread; }

  // Evaluate()'s coefficient without visibility (Transfer::unoccluded), for
  // any pair, the same kernel at the same settings. Thread-safe.
  float Unoccluded(NodeId receiver, NodeId emitter) const;

  // The coefficient from the point `x` (unit normal `n`) of a surface to
  // `emitter`: the point form factor of a surface, the A/4 disk of a cluster.
  double PointKernel(const glm::dvec3& x, const glm::dvec3& n, NodeId emitter) const;
  // PointKernel at several points of one normal (`out` as long as `xs`).
  void PointKernels(std::span<const glm::dvec3> xs, const glm::dvec3& n, NodeId emitter, std::span<double> out) const;
  // Distance from `x` to `emitter`: to the polygon of a surface, to the
  // bounding sphere of a cluster (0 inside).
  double DistanceTo(const glm::dvec3& x, NodeId emitter) const;

  // Unoccluded() from a leaf element whose corners PrepareLeaf() found once
  // for many emitters. For the leaf kernel correction, which needs one per
  // leaf and inherited link. Thread-safe.
  struct Leaf {
    uint32_t element;
    std::array<glm::vec3, 4> corners;
    int corner_count;
  };
  Leaf PrepareLeaf(uint32_t element) const;
  float LeafUnoccluded(const Leaf& leaf, NodeId emitter) const;

 private:
  // The centre-to-centre kernel of a link with a cluster at either end;
  // sets *must_refine where the model does not hold.
  float ClusterKernel(NodeId receiver, NodeId emitter, bool* must_refine) const;
  // FormFactor between two elements (0 on the same polygon).
  transport::FormFactorResult SurfaceFormFactor(uint32_t receiver, uint32_t emitter) const;
  float Visibility(NodeId receiver, NodeId emitter, uint32_t* rays, SeenSamples* seen = nullptr) const;
  // Visibility between two elements: the emitter's end of each ray drawn by
  // solid angle from the receiver's (transport/solid_angle_sampling.h).
  float SurfaceVisibility(uint32_t receiver, uint32_t emitter, uint64_t seed, int n, uint32_t* rays) const;
  Transfer EvaluateImpl(NodeId receiver, NodeId emitter, bool shaft_clear, bool defer_visibility) const;
  // Visibility sample points on `node` that can exchange light with `other`,
  // and the front normal of the surface each lies on (same size as `out`).
  // `sample_index`: for a cluster, the index of the cluster's sample each
  // point is (kNoSample: its centre, or a surface's point); empty: not asked.
  static constexpr uint8_t kNoSample = 0xFF;
  void SamplePoints(NodeId node, NodeId other, uint64_t seed, std::span<glm::vec3> out, std::span<glm::vec3> normals,
                    std::span<uint8_t> sample_index = {}) const;

  const Hierarchy& hierarchy_;
  const class Visibility* visibility_;
  TransferOptions options_;
  uint32_t sample_cache_slots_ = 0;  // UseSampleCache
};

}  // namespace hrad
