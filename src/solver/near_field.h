// NearField: the light of near surfaces gathered again at points, through
// the standard solver's own links, for the lit scene.
//
// A leaf is a constant element, and what it gathers through its
// ancestors' links is their receiver's mean, pushed down. Where a link's
// emitter is near compared with its receiver (a wall meeting the ceiling, a
// box on the floor, the light seen by the top of a wall), the light varies
// fast across the receiver: a leaf at its edge was given the receiver's
// mean (the Cornell box's back wall was 75% too bright in the 2 cm under
// the ceiling: the wall's quarter took the light's mean), and the leaves'
// means, averaged at their shared corners, drew every crease as bright as
// the middle. Two figures serve the lit scene's writer:
//
//  - At(x): what near surfaces reflect to the point x,
//      s * sum over near links arriving at x's leaf, its ancestor elements
//          and the clusters that hold its polygon, of V * K(x, e) * (B - E)(e),
//    K the point kernel (TransferEvaluator::PointKernel: the exact point
//    form factor of a surface, Lambert's contour formula; a cluster's
//    disk), V the link's visibility estimate, B - E what the emitter e
//    reflects (what it emits is DirectLight's, output/direct_light.h), s
//    the solve's delivery scale. The writer puts its variation across a
//    leaf in place of the leaves' mean of it.
//  - LeafShift(leaf): what the leaf lacks of its own mean, over the near
//    links of its ancestor elements and clusters (which the solve pushed
//    down to it as their receiver's mean, a cluster's with the polygon's
//    cosine), s * sum of V * B(e) * (k_leaf - k_given), B with its
//    emission, k_leaf the mean of the point kernel at the leaf's Gauss
//    points. (SolverOptions::leaf_correction does the like in the solve,
//    for every link at every refinement; this changes what is shown, not
//    what the leaves send, once: with At, the Cornell box's RMS per point
//    against a 1,024-path reference 0.127 -> 0.086 in 0.13-0.15 s of wall
//    time, where --leaf-correction got 0.095 in 0.70 s.)
//
// A link is near where the gap between its receiver and its emitter is
// under kNearGap times the receiver's radius (a cluster's: that of its
// largest polygon, and then for each polygon its own). Further links vary
// across the receiver by less than about a tenth, and stay in the means:
// on the Cornell box 2 radii got RMS 0.101, 4 radii 0.0909, 8 radii
// 0.0862, every link 0.0859 (at --epsilon 1e-5: 0.059, 0.055, 0.054); on
// SH 8 radii against 4 cost the build 1.25x and the output 1.09x (RMS
// 0.2275 against 0.2296).
//
// Cost: a near link descends its receiver's subtree until a node is smooth
// for it (the emitter more than kSmoothDiameters of the node's diameters
// away), where its point kernel is sampled at four Gauss points (three on
// a triangle) and added to the node's bilinear (linear) fit; only leaves
// reached before that evaluate its kernel at each point. A point then sums
// its ancestors' fits. (Every point against every near link cost the SH
// hall's output 97 s against 5.4 s.)
//
// With SolverOptions::level_sums the leaves' levelling factors are left
// out of what the links gave (the Cornell box 0.117 -> 0.085 with it all
// the same).
//
// The corrections keep each polygon's mean (per polygon, the points' sums
// of solution and reference on the Cornell box move by under 1% but at the
// short box's face, 7.8% -> 5.9% too bright); the mean of the points'
// relative errors does move (+0.05% -> -0.95%), as creases, which were too
// bright, darken.
//
// Thread-safe once built (reads only). Holds references to the hierarchy
// (with its clusters), the links and the state, which must outlive it.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "hierarchy/hierarchy.h"
#include "solver/exposed_radiosity.h"
#include "solver/radiosity_state.h"
#include "transport/link.h"
#include "transport/transfer.h"
#include "util/parallel.h"

namespace hrad {

class NearField {
 public:
  // The gap, in receiver radii, under which a link is near.
  static constexpr float kNearGap = 8.f;
  // A node is smooth for an emitter this many of its diameters away
  // (at 4 radii: the Cornell box's RMS 0.0909 at 1, 0.0907 at 2; SH's fits 7.3 M
  // against 15 M).
  static constexpr double kSmoothDiameters = 1.0;
  // A link that brings its receiver less than this share of the
  // receiver's own radiosity (per unit of reflectance) is left in the
  // means (at 4 radii): the Cornell box 0.0909 either way, SH 1.40 M near links of
  // 2.02 M; at 1e-2 the box lost a third of the gain (0.102).
  static constexpr float kLeastShare = 1e-3f;

  // REQUIRES: `links` and `state` are the solve's last (the radiosity of
  // its last push-pull). `leaf_corrected`: the solve ran with
  // SolverOptions::leaf_correction, whose leaves took their own kernels
  // of their ancestor elements' links (LeafShift then counts only the
  // clusters' links: twice corrected, the Cornell box's mean was -2.6%).
  // Builds the fits in parallel on `pool`.
  NearField(const Hierarchy& hierarchy, std::span<const Link> links, const RadiosityState& state,
            glm::vec3 delivery_scale, bool leaf_corrected, ThreadPool& pool);

  // One polygon's constants, found once for all its points.
  struct Polygon {
    uint32_t polygon = 0;
    glm::dvec3 normal{0.0};
  };
  void Prepare(uint32_t polygon, Polygon& out) const;

  // At(x) and LeafShift (see above), W/m^2 of irradiance. `centre`: a point
  // inside the leaf.
  glm::vec3 At(const Polygon& polygon, glm::vec3 point) const;
  glm::vec3 LeafShift(const Polygon& polygon, glm::vec3 centre) const;

  // The channel sum of what the far links (those not near) gave
  // `element` of what their emitters reflect (B - E), and what the
  // clusters holding `polygon` gave it through theirs, with its cosine:
  // where a leaf's far light was gathered (LeafPatch::gathered).
  float FarGathered(uint32_t element) const { return far_element_[element]; }
  float FarFromClusters(uint32_t polygon) const { return far_from_clusters_[polygon]; }

  // Whether any near link reaches the polygon (else At and LeafShift are 0 on it).
  bool Reaches(uint32_t polygon) const { return !exact_[polygon].empty() || !fits_[polygon].empty(); }
  size_t near_links() const { return near_links_; }
  size_t bytes() const;

  // A near link that reaches a leaf before it is smooth: evaluated there.
  struct Exact {
    uint32_t leaf;
    uint32_t code;    // link index << 1 | 1 where the leaf's side is b
    bool inherited;   // from an ancestor (false: the leaf's own link)
  };
  // A node's fits: the kernel samples at its fit points, summed over the
  // links smooth there, weighted by V B (`full`) and V (B - E) (`reflected`).
  struct Fit {
    std::array<glm::vec3, 4> full{};
    std::array<glm::vec3, 4> reflected{};
  };

 private:
  // Each cluster's emission into cluster_emission_; returns each
  // cluster's largest polygon radius.
  std::vector<float> SumClusters();
  // The near ends of the links into the arrival indexes.
  void IndexNearLinks(const std::vector<float>& polygon_radius, ThreadPool& pool);
  // FarGathered and FarFromClusters, from the links whose ends are not
  // near (bit 0: a, bit 1: b).
  void GatherFar(const std::vector<uint8_t>& near_end);
  // B, and B - E, of an emitter.
  glm::vec3 Radiosity(NodeId emitter) const;
  glm::vec3 Reflected(NodeId emitter) const;
  // What `emitter` reflects to the point x (normal n) by its point kernel
  // (without visibility): an element's parts near x, down its subtree until
  // x is kEmitterSmoothDiameters of a part's diameters away, each its own
  // (the solve's emitter of a near link is often an element far coarser
  // than the leaves it holds: the floor in front of the Cornell box's short
  // box, whose mean holds the lit floor and the box's shadow; at 0.5 against
  // 1 diameter, the near field's build on SH 16.8 s against 18.1 s of solve
  // with the same RMS, 0.2248; the Cornell box 0.0661 against 0.0654, MH
  // 0.2930 against 0.2915).
  static constexpr double kEmitterSmoothDiameters = 0.5;
  struct Sent {
    glm::vec3 full;       // of B
    glm::vec3 reflected;  // of B - E
  };
  Sent EmitterAt(const glm::dvec3& x, const glm::dvec3& normal, NodeId emitter) const;
  // Whether x is near enough to `element` to take its children apart
  // (within kEmitterSmoothDiameters of its diameters; a NaN distance parts).
  bool Parts(const glm::dvec3& x, NodeId element) const;
  // EmitterAt at each of `xs` (at most 4) into `out`, as one batch of
  // kernels where no point parts the emitter.
  void EmitterAtPoints(std::span<const glm::dvec3> xs, const glm::dvec3& normal, NodeId emitter,
                       std::span<Sent> out) const;
  static constexpr size_t kDescentStack = 128;  // 3 a level and one: 31 levels deep at most
  // The gap between `receiver`'s bounding sphere and `emitter` (0 where they meet).
  double Gap(NodeId receiver, NodeId emitter) const;
  // The elements from the polygon down to the leaf holding `point`, into
  // `path` (the leaf last); returns how many, and the point's parameters.
  size_t PathTo(uint32_t polygon, glm::vec3 point, std::array<uint32_t, 64>& path, glm::vec2& uv) const;
  // The world positions of an element's fit points (element_fit.h) into
  // `xs`; returns how many (4 on a quad, 3 on a triangle).
  size_t FitPoints(uint32_t element, uint32_t polygon, bool quad, std::array<glm::dvec3, 4>& xs) const;
  // The near links of one polygon's elements, down their subtrees.
  void BuildPolygon(uint32_t polygon);
  // The reflected fit of an element of `polygon` (null: none).
  const std::array<glm::vec3, 4>* FitOf(uint32_t polygon, uint32_t element) const {
    const uint32_t i = fit_index_[element];
    return i == kNoFit ? nullptr : &fits_[polygon][i];
  }
  // A near link on its way down a polygon's subtree. `inherited`: from an
  // ancestor of the element it waits at, or a cluster (false: a leaf's own).
  struct Pending {
    uint32_t code;
    bool inherited;
  };
  struct PolygonBuild {
    uint32_t polygon;
    bool quad;
    glm::dvec3 normal;
    std::vector<Exact>& exact;
    std::vector<Fit> fits;  // of the polygon's elements (fit_index_), until the leaves' shifts are found
    // Per depth: the links waiting at the element being placed, and those
    // it passes to its children.
    std::vector<std::vector<Pending>> levels, down;
  };
  // Top down from `element` (its waiting links in b.levels[depth]): each
  // link goes into the fit of the first node smooth for it on every path,
  // or into the exact list of a leaf.
  void Place(uint32_t element, size_t depth, PolygonBuild& b);
  // A leaf's shift (without the delivery scale): `path` from the polygon
  // down to the leaf, `given` what its ancestors and clusters gave it.
  glm::vec3 ShiftOf(const PolygonBuild& b, std::span<const uint32_t> path, glm::vec3 given) const;
  // The exact links of `leaf` (sorted by leaf within its polygon).
  std::span<const Exact> ExactOf(uint32_t polygon, uint32_t leaf) const;

  const Hierarchy& hierarchy_;
  std::span<const Link> links_;
  const RadiosityState& state_;
  glm::vec3 delivery_scale_;
  bool leaf_corrected_;
  TransferEvaluator transfer_;  // its point kernels only (no visibility)
  // The near links arriving at each element, and at each cluster those
  // near enough to one of its polygons (CSR, link index << 1 | 1 at b).
  std::vector<uint32_t> element_first_, element_arrivals_;
  std::vector<uint32_t> cluster_first_, cluster_arrivals_;
  std::vector<glm::vec3> cluster_emission_;  // area-weighted mean emission of each cluster's polygons
  // What a cluster sends through each near link, as the solve sent it
  // (solver/exposed_radiosity.h), and the factor for link `l` from `emitter`.
  ExposedRadiosity exposed_;
  float Ratio(const Link& l, NodeId emitter) const;
  // Per element: where its fit is in its polygon's, and (leaves) its
  // shift; per polygon, the fits' reflected parts (48 bytes each).
  static constexpr uint32_t kNoFit = UINT32_MAX;
  std::vector<uint32_t> fit_index_;
  std::vector<std::vector<std::array<glm::vec3, 4>>> fits_;
  std::vector<glm::vec3> shift_;
  // While building: per element what its near links gave it (V B
  // k_receiver), per polygon what the clusters' did.
  std::vector<glm::vec3> given_;
  std::vector<glm::vec3> cluster_given_;
  std::vector<std::vector<Exact>> exact_;  // per polygon
  std::vector<float> far_element_;         // FarGathered, per element
  std::vector<float> far_from_clusters_;   // FarFromClusters, per polygon
  size_t near_links_ = 0;
};

}  // namespace hrad
