// Surface-to-surface form factors (geometry only: no visibility).
//
// Polygons are 3 or 4 corners (the point kernel takes any convex polygon),
// counter-clockwise seen from the front; the front normal is
// geometry::Normal. Arithmetic is double inside, float at the interface.
//
// Three estimates of F_{R->E}, the fraction of the power leaving a
// Lambertian receiver patch R that arrives at the emitter E (equivalently,
// the fraction of E's radiosity that R gathers):
//  - the exact kernel: Lambert's contour integral gives the differential-area-
//    to-polygon form factor in closed form, and R is integrated by Gauss-
//    Legendre rules: one fixed rule where the kernel is smooth over R, or an
//    adaptive quadrature that subdivides towards shared or touching edges,
//    where it is not;
//  - near, the double contour integral over both edges' loops
//    (transport/contour_form_factor.h), exact where the two wholly face
//    each other;
//  - the far field: the classical point-to-disk approximation at the
//    centroids, correct to O((size / distance)^2).
// FormFactor() picks between them by distance over size.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "util/random.h"

namespace hrad::transport {

// Exact form factor from the differential area at `x` with unit normal `n`
// to the convex polygon `polygon`, by Lambert's contour formula
//   F = 1/(2 pi) sum_i angle(r_i, r_{i+1}) n . unit(r_{i+1} x r_i),  r_i = p_i - x,
// after clipping the polygon to the half-space in front of x (n . (p - x) >= 0).
// Only the emitter's front side emits: 0 when x is behind or on its plane.
// Always finite and in [0, 1], also for x on an edge or corner, and for
// degenerate edges or a degenerate polygon (0).
double PointToPolygonFormFactor(const glm::dvec3& x, const glm::dvec3& n, std::span<const glm::vec3> polygon);
// The same at several points of one normal (the polygon prepared once).
// REQUIRES: out.size() == xs.size().
void PointToPolygonFormFactors(std::span<const glm::dvec3> xs, const glm::dvec3& n, std::span<const glm::vec3> polygon,
                               std::span<double> out);

// Classical point-to-disk approximation: differential area at `x` (normal `n`)
// to a disk of area `area` centred at `c` with unit normal `nc`,
//   F = cos(theta_x) cos(theta_c) area / (pi d^2 + area),
// exact for a coaxial disk, 0 when either side faces away.
double PointToDiskFormFactor(const glm::dvec3& x, const glm::dvec3& n, const glm::dvec3& c, const glm::dvec3& nc,
                             double area);

// Point-to-disk approximation between the centroids of R and E, E taken as a
// disk of its own area. Cheap; accurate only far away (see FormFactor).
double FarFieldFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter);

struct FormFactorOptions {
  // The adaptive quadrature stops when its error estimate is below
  // max(rel_tol * F, abs_tol * min(1, A_E / A_R)) (F_{R->E} <= A_E / A_R) ...
  double rel_tol = 1e-3;
  double abs_tol = 1e-7;
  // ... or when it reaches one of these limits (then `converged` is false).
  int max_depth = 12;            // quad-tree levels of the receiver's parameter square
  int max_evaluations = 100000;  // point-kernel evaluations
  int order = 4;                 // Gauss-Legendre points per axis and cell, 1..16
  // FormFactor() uses the far field when the centroids are more than
  // far_field_ratio times the larger polygon diameter apart; <= 0: never.
  double far_field_ratio = 10.0;
  // Nearer, FormFactor() uses one fixed Gauss rule where the point form
  // factor is smooth over R (see GradedRuleOrder), the adaptive quadrature
  // only where E is closer than half of R's diameter or the two do not
  // wholly face each other; false: always the adaptive quadrature.
  bool graded_rules = true;
  // Where FormFactor() finds no fixed rule near enough (the surfaces touch
  // or nearly touch), it integrates the clipped pair by the double contour
  // integral (transport/contour_form_factor.h: exact, ~50x cheaper); false:
  // by the adaptive quadrature, to rel_tol. PolygonToPolygonFormFactor is
  // always the quadrature.
  bool contour_near_field = true;
};

struct FormFactorResult {
  double value = 0.0;  // F_{R->E}, in [0, 1]
  // Estimated absolute error of `value`: for the quadrature, the sum over its
  // cells of |one rule on the cell - the same rule on its four children|
  // (the value is the finer of the two). It can miss a feature thinner than
  // the rule's spacing: a receiver passing an emitter's edge at a gap g much
  // smaller than the polygons has a layer of width ~g that is seen only at a
  // tight rel_tol (box 1e-3 above a floor: 0.13% off, estimate 0.003%, until
  // rel_tol 1e-5). For the far field: value * (diameter / distance)^2.
  double error = 0.0;
  // Point-kernel evaluations (0 for the far field); the contour integral's
  // closed-form edge integrals count a quarter each (the cost of one).
  int evaluations = 0;
  bool far_field = false;
  // FormFactor's fixed rule: its order; -1 where the two do not face each
  // other at all (value exactly 0); 0 for the quadrature or the far field.
  int rule_order = 0;
  bool converged = true;  // false if a quadrature limit stopped it first
};

// F_{R->E} = (1/A_R) integral over R of PointToPolygonFormFactor(x, n_R, E) dx,
// by globally adaptive quadrature on R's parameter square: each cell carries an
// order x order tensor Gauss-Legendre rule and the same rule on its four
// children; the cell with the largest difference is split next. Before that,
// cells larger than both the emitter and their gap to it are split (so a small
// emitter close by is not stepped over). Triangles use the collapsed square
// (the bilinear map with corners p0 p1 p2 p2).
// REQUIRES: receiver has 3 or 4 corners (a planar convex quad).
FormFactorResult PolygonToPolygonFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter,
                                            const FormFactorOptions& options = {});

// F_{R->E} by one order x order tensor Gauss-Legendre rule on R's parameter
// square: no error control, order^2 point kernels. Accurate only where the
// point form factor is smooth over R (R small against its distance to E).
// REQUIRES: receiver has 3 or 4 corners; order in 1..16.
double RuleFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter, int order);

// Distance from `x` to the convex polygon (its nearest point, edges included).
double DistanceToPolygon(const glm::dvec3& x, std::span<const glm::vec3> polygon);

// The order of the fixed rule on R that is as accurate as the adaptive
// quadrature at its default tolerance, from the gap = distance from R's
// centroid to E / R's diameter: 2 beyond 3.5, 3 beyond 1, 4 beyond 1/4, 6
// beyond 1/10; 0 nearer (no fixed rule will do). The kernel varies over R as diameter /
// distance, so a rule exact for polynomials of degree 2 order - 1 loses
// about (1 / gap)^(2 order). FormFactorTest.GradedRulesMatchTheAdaptive-
// Quadrature measures it on random pairs that face each other: worst 0.09%
// (order 2), 0.02% (4 and 6). Only for such pairs: where one straddles or
// partly faces away from the other the kernel has a kink (its horizon).
int GradedRuleOrder(double gap);

// The far field when the polygons are far apart for their size (see
// FormFactorOptions::far_field_ratio), else the fixed rule of
// GradedRuleOrder where there is one (FormFactorOptions::graded_rules; its
// result has no error estimate: `error` 0), else the double contour
// integral of the two clipped to face each other (contour_near_field;
// doc/solver.md, "The near-field contour integral"), else
// PolygonToPolygonFormFactor's quadrature, except that there, on pieces
// clipped to face each other, a first cell far from E for its size takes
// GradedRuleOrder's rule too (no children, no error estimate;
// doc/solver.md, "The near-field quadrature"). Receivers of more than four
// corners and emitters of eight or more always take the quadrature.
FormFactorResult FormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter,
                            const FormFactorOptions& options = {});

// True when the two exchange no light by their planes alone: no corner of
// one lies in front of the other's plane (by more than 1e-6 of the larger
// diameter, the slack of FormFactor's clip), as for coplanar polygons or
// a pair back to back. FormFactor is then exactly 0 (it asks this first),
// so a caller may skip the pair unevaluated. Either polygon degenerate
// (no normal) counts as facing away.
bool FacesAway(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter);

// Largest distance between two corners.
double Diameter(std::span<const glm::vec3> polygon);

// `out.size()` jittered strata of the unit square, one point each, drawn from
// `rng` (two Uniform() draws a stratum, u first). Pattern: rows =
// round(sqrt(n)) rows, row j cut into n/rows columns (the first n % rows rows
// get one more); stratum k (row-major) gets its corner + its size x the two
// draws. Where the rows' columns differ, a row's height is its share of the
// points (columns / n), so that every stratum has area 1/n and the points are
// uniform (equal rows before 2026-12-25: for 8 points the last row's third of
// the square had 2 of them); where they are equal (4, 16, 64) that is 1/rows.
void StratifiedSquare(Rng& rng, std::span<glm::dvec2> out);

// `out.size()` jittered stratified points, uniform by area on a triangle or a
// planar convex quad, the same for the same seed on every platform: the
// strata of StratifiedSquare (drawn from Rng(seed)) mapped to the polygon by
// an area-preserving map: a triangle by barycentrics (1 - sqrt(u), sqrt(u)
// (1 - v), sqrt(u) v); a parallelogram bilinearly; any other quad as the
// triangles (p0 p1 p2) and (p0 p2 p3), u split between them in proportion to
// their areas.
// REQUIRES: polygon has 3 or 4 corners.
void StratifiedPoints(std::span<const glm::vec3> polygon, uint64_t seed, std::span<glm::vec3> out);
std::vector<glm::vec3> StratifiedPoints(std::span<const glm::vec3> polygon, int n, uint64_t seed);

}  // namespace hrad::transport
