// Points of a polygon drawn as seen from a point: with density proportional
// to the solid angle they subtend there (Arvo 1995, "Stratified sampling of
// spherical triangles"), the emitter end of a link's visibility rays.
//
// Why: a link's visibility is the integral of G V over the two ends divided
// by that of G (G = cos cos / (pi r^2)). With both ends drawn by area the
// few rays of a link estimate it as a ratio whose weights are the pairs'
// G: where G varies by orders of magnitude across the pair (two large
// polygons meeting at an edge, a floor and the box standing on it) four
// pairs almost never draw the near part, where the ends see each other
// best, and the estimate falls towards the plain fraction of unblocked
// pairs: too dark, the more so the coarser the link (doc/solver.md, "A
// link's visibility rays").
#pragma once

#include <array>
#include <span>

#include <glm/vec3.hpp>

namespace hrad::transport {

struct SolidAngleSample {
  glm::dvec3 point{0.0};      // on the polygon
  glm::dvec3 direction{0.0};  // unit, from x to point
};

// Below this solid angle (steradians) a polygon is not drawn so: it is
// small for its distance, the kernel is nearly constant over it and an
// area sample does as well, without the spherical triangle's cancellation.
inline constexpr double kLeastSampledSolidAngle = 1e-4;

// Draws points of one polygon (a triangle or a planar convex quad, whose
// triangles (p0 p1 p2), (p0 p2 p3) are chosen in proportion to their solid
// angles) seen from one point x. What depends on x alone (the spherical
// triangles' corners and angles) is found once, so that drawing again, as
// rejection sampling does, costs a few sines and square roots.
class SolidAngleSampler {
 public:
  // REQUIRES: polygon has 3 or 4 corners.
  SolidAngleSampler(const glm::dvec3& x, std::span<const glm::vec3> polygon);

  // The polygon's solid angle seen from x; 0 where nothing can be drawn
  // (x in the polygon's plane, below kLeastSampledSolidAngle, degenerate).
  double solid_angle() const { return whole_; }

  // A point drawn from (u1, u2) in [0, 1)^2 with density proportional to
  // solid angle; a stratified (u1, u2) gives stratified directions.
  // Returns false where rounding leaves no direction (or solid_angle() is 0).
  bool Sample(double u1, double u2, SolidAngleSample* out) const;

 private:
  struct Triangle {
    glm::dvec3 a, b, c;  // unit directions from x to the corners
    glm::dvec3 corner;   // a corner, and the plane's normal, for the hit point
    glm::dvec3 normal;
    double cos_alpha = 0.0, sin_alpha = 0.0;  // the angle at a
    double cos_ab = 0.0;
    double area = 0.0;  // solid angle
  };
  bool Setup(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, Triangle* t) const;

  glm::dvec3 x_;
  std::array<Triangle, 2> triangles_;
  int count_ = 0;
  double whole_ = 0.0;
};

}  // namespace hrad::transport
