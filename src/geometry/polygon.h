// Small geometry on input polygons (triangles and planar convex quads given
// as 3 or 4 corners), shared by every module above it.
#pragma once

#include <span>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace hrad::geometry {

// Area vector: normal * area, for a planar polygon with corners in order
// (Newell's method, exact for planar polygons and stable for slivers).
// (The sum in the order of the corners, each corner converted once and no
// index wrapped by a division: it is on the solver's hot paths, through
// Hierarchy::Normal, at a few per link evaluated.)
inline glm::dvec3 AreaVector(std::span<const glm::vec3> c) {
  glm::dvec3 n(0.0);
  if (c.empty()) return n;
  const glm::dvec3 first(c[0]);
  glm::dvec3 a = first;
  for (size_t i = 1; i < c.size(); ++i) {
    const glm::dvec3 b(c[i]);
    n += glm::cross(a, b);
    a = b;
  }
  n += glm::cross(a, first);
  return 0.5 * n;
}

inline double Area(std::span<const glm::vec3> c) { return glm::length(AreaVector(c)); }

// Unit normal of the front side; (0,0,0) for a degenerate polygon.
inline glm::vec3 Normal(std::span<const glm::vec3> c) {
  glm::dvec3 n = AreaVector(c);
  double len = glm::length(n);
  return len > 0.0 ? glm::vec3(n / len) : glm::vec3(0.f);
}

inline glm::vec3 Centroid(std::span<const glm::vec3> c) {
  glm::dvec3 s(0.0);
  for (const auto& p : c) s += glm::dvec3(p);
  return glm::vec3(s / static_cast<double>(c.size()));
}

// True if the four corners form a planar convex quad: every corner turns the
// same way around the normal, and no corner is off the mean plane by more than
//   rel_tol * diameter + 8 * FLT_EPSILON * (largest |coordinate| of the corners).
// The second term allows for float storage: a corner exactly on the plane in
// exact arithmetic is moved by up to half an ulp of its coordinates once
// rounded to float, which is an absolute error that grows with the distance
// from the origin, not with the quad's size. Without it a small exactly planar
// quad (a sphere's band cell, a few centimetres across) hundreds of metres
// from the origin is refused and gets split into triangles. The term is a few
// times that rounding (half an ulp is at most 0.5 * FLT_EPSILON * |x| per
// coordinate, so at most ~0.9 * FLT_EPSILON * max|x| off the plane) and, at
// 300 m, still under 0.3 mm.
bool IsPlanarConvexQuad(std::span<const glm::vec3, 4> q, double rel_tol = 1e-4);

}  // namespace hrad::geometry
