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
// link's visibility rays"). Drawn by solid angle, a sample's weight
// G / density is cos_r x solid angle / pi, at most 2.
#pragma once

#include <span>

#include <glm/vec3.hpp>

namespace hrad::transport {

struct SolidAngleSample {
  glm::dvec3 point{0.0};     // on the polygon
  glm::dvec3 direction{0.0}; // unit, from x to point
  double solid_angle = 0.0;  // the whole polygon's, seen from x (0: no sample)
};

// Below this solid angle (steradians) SampleBySolidAngle draws nothing: the
// polygon is small for its distance, the kernel is nearly constant over it
// and an area sample does as well, without the spherical triangle's
// cancellation.
inline constexpr double kLeastSampledSolidAngle = 1e-4;

// A point of `polygon` (a triangle or a planar convex quad, whose two
// triangles (p0 p1 p2), (p0 p2 p3) are chosen in proportion to their solid
// angles) drawn from (u1, u2) in [0, 1)^2 with density proportional to solid
// angle as seen from x; a stratified (u1, u2) gives stratified directions.
// solid_angle is 0 (and nothing drawn) where x lies in the polygon's plane,
// the polygon subtends less than kLeastSampledSolidAngle, or rounding
// leaves no direction.
// REQUIRES: polygon has 3 or 4 corners.
SolidAngleSample SampleBySolidAngle(const glm::dvec3& x, std::span<const glm::vec3> polygon, double u1, double u2);

// The solid angle of the triangle (a, b, c) seen from x (Van Oosterom and
// Strackee 1983), in [0, 2 pi].
double TriangleSolidAngle(const glm::dvec3& x, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

}  // namespace hrad::transport
