// What the load-time repairs that cut polygons share (coplanar overlaps,
// pierced polygons): a polygon's corners and plane in double, a convex
// polygon clipped by a plane, and the cut polygons replaced by their
// pieces in the scene.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "hrad/scene.h"

namespace hrad::cutting {

using Loop = std::vector<glm::dvec3>;

struct Plane {
  glm::dvec3 n;  // unit front normal (0 for a degenerate polygon)
  double d;      // n . x on the plane
  double area;
};

// A convex polygon of at most 12 corners on the stack, for tests that run
// for every candidate pair (millions of them in XL).
struct Small {
  std::array<glm::dvec3, 12> v;
  size_t n = 0;
  size_t size() const { return n; }
  const glm::dvec3& operator[](size_t i) const { return v[i]; }
  void clear() { n = 0; }
  void push_back(const glm::dvec3& x) {
    if (n < v.size()) v[n++] = x;
  }
};

// A polygon's corners in double, as a Loop or a Small.
template <typename Poly>
Poly CornersAs(const Scene& s, size_t p) {
  const std::array<glm::vec3, 4> c = s.Corners(p);
  Poly out;
  for (int i = 0; i < s.VertexCount(p); ++i) out.push_back(glm::dvec3(c[static_cast<size_t>(i)]));
  return out;
}

Plane PlaneOf(const Scene& s, size_t p);

// The area of a planar loop whose plane's normal is n.
template <typename Poly>
double LoopArea(const Poly& l, glm::dvec3 n) {
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < l.size(); ++i) sum += glm::cross(l[i], l[(i + 1) % l.size()]);
  return 0.5 * std::abs(glm::dot(sum, n));
}

// The part of `in` where m . (x - p) >= 0 (keep) or <= 0 (!keep), into
// `out` (Sutherland-Hodgman against one plane; emptied below 3 corners).
template <typename Poly>
void Clip(const Poly& in, glm::dvec3 m, glm::dvec3 p, bool keep, Poly& out) {
  out.clear();
  const double sign = keep ? 1.0 : -1.0;
  for (size_t i = 0; i < in.size(); ++i) {
    const glm::dvec3& a = in[i];
    const glm::dvec3& b = in[(i + 1) % in.size()];
    const double da = sign * glm::dot(m, a - p), db = sign * glm::dot(m, b - p);
    if (da >= 0.0) out.push_back(a);
    if ((da >= 0.0) != (db >= 0.0)) out.push_back(a + (da / (da - db)) * (b - a));
  }
  if (out.size() < 3) out.clear();
}

inline Loop ClipLoop(const Loop& loop, glm::dvec3 m, glm::dvec3 p, bool keep) {
  Loop out;
  Clip(loop, m, p, keep, out);
  return out;
}

// A polygon cut, and the convex pieces (in its plane, wound as it was)
// that replace it; no pieces: it is removed.
struct CutPolygon {
  uint32_t polygon;
  std::vector<Loop> pieces;
};

// Replaces each cut polygon by its pieces, in its place in the polygon
// list (the order is otherwise kept: neighbours stay together), with the
// cut polygon's material, on new vertices, each piece as a fan of quads
// and at most one triangle, leaving out triangles of area <= min_area_share
// x the cut polygon's area. Returns the polygons the pieces made.
size_t ReplaceByPieces(Scene& scene, const std::vector<CutPolygon>& cuts, double min_area_share);

}  // namespace hrad::cutting
