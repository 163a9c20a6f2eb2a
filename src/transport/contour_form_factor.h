// The form factor between two polygons that wholly face each other, by the
// double contour integral (Stokes' theorem applied to both areas; Sparrow
// 1963, Mitalas & Stephenson 1966):
//
//   A_R F_{R->E} = 1/(2 pi) sum over edges i of R, j of E of
//                  (t_i . t_j) integral_i integral_j ln |x - y| dy dx,
//
// t the edges' unit directions, both contours counter-clockwise seen from
// their fronts. Why: where the two surfaces touch or nearly touch (a wall on
// a floor, a table's foot, a shelf just above a board) the point kernel is
// not smooth over the receiver and the area quadrature needed ~1,200 point
// kernels a pair at 3e-3 (doc/solver.md, "The near-field quadrature");
// here the inner integral along an edge is closed-form, the pair of
// parallel edges (most of architecture's pairs; perpendicular ones add 0)
// is closed-form too, and only skew pairs take a 1D Gauss rule, graded
// towards the inner edge's ends and its closest approach, where the
// integrand's derivative has its logarithmic or kink singularities.
//
// Valid only when every point of each polygon is in front of the other's
// plane (no horizon crosses either), as after FormFactor's clipping, and
// without occlusion. Exact there but for that 1D rule and rounding: the
// terms cancel by up to the ratio of the larger polygon's size to the
// smaller's squared, which double precision absorbs for any two polygons of
// one scene.
#pragma once

#include <span>

#include <glm/vec3.hpp>

namespace hrad::transport {

struct ContourFormFactorResult {
  double value = 0.0;   // F_{R->E}, clamped to [0, 1]
  double error = 0.0;   // a bound on |value - F|: rounding, and the 1D rule's
  int evaluations = 0;  // closed forms evaluated (G or H: each a log and an angle)
};

// REQUIRES: both convex and planar, 3 to 8 corners, counter-clockwise from
// the front, each wholly in front of (or on) the other's plane.
ContourFormFactorResult ContourFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter);

}  // namespace hrad::transport
