#include "transport/clear_shaft.h"

#include <algorithm>
#include <array>
#include <span>

#include <glm/geometric.hpp>


namespace hrad {

namespace {

// n . x - d: above 0 outside the hull.
struct Plane {
  glm::dvec3 n;
  double d;
};

struct Shaft {
  std::array<glm::dvec3, 8> points;
  size_t point_count = 0;
  // At most: the two polygons' planes, and one through each edge of either
  // and each corner of the other (4 x 4 twice).
  std::array<Plane, 34> planes;
  size_t plane_count = 0;
  glm::dvec3 lo{0.0}, hi{0.0};
  std::span<const glm::dvec3> hull() const { return {points.data(), point_count}; }
};

// The plane through a, b, c, kept (facing out) where every hull point lies
// on one side of it: a face plane of the hull. A plane missed (rounding)
// only makes the test more conservative: the planes kept bound a region
// that holds the hull whatever subset of them is kept.
void AddIfFace(Shaft& s, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, double slack) {
  glm::dvec3 n = glm::cross(b - a, c - a);
  const double len = glm::length(n);
  if (!(len > 0.0)) return;
  n /= len;
  const double d = glm::dot(n, a);
  bool inside_below = true, inside_above = true;
  for (const glm::dvec3& p : s.hull()) {
    const double x = glm::dot(n, p) - d;
    inside_below = inside_below && x <= slack;
    inside_above = inside_above && x >= -slack;
  }
  if (inside_below == inside_above) return;  // cuts the hull (or a flat hull: not used)
  s.planes[s.plane_count++] = inside_below ? Plane{n, d} : Plane{-n, -d};
}

// Planes through each edge of `from` and each corner of `to`.
void AddSides(Shaft& s, std::span<const glm::dvec3> from, std::span<const glm::dvec3> to, double slack) {
  for (size_t i = 0; i < from.size(); ++i) {
    const glm::dvec3& a = from[i];
    const glm::dvec3& b = from[(i + 1 == from.size()) ? 0 : i + 1];
    for (const glm::dvec3& c : to) AddIfFace(s, a, b, c, slack);
  }
}

// Whether the polygon `q` stays out of the hull (see the header).
bool OutOfShaft(const Shaft& s, std::span<const glm::dvec3> q, double tolerance) {
  // The hull on one side of q's plane, touching allowed. (Newell's sum.)
  glm::dvec3 area(0.0);
  for (size_t i = 0; i < q.size(); ++i) area += glm::cross(q[i], q[(i + 1 == q.size()) ? 0 : i + 1]);
  const double len = glm::length(area);
  if (len > 0.0) {
    const glm::dvec3 n = area / len;
    bool below = true, above = true;
    for (const glm::dvec3& p : s.hull()) {
      const double x = glm::dot(n, p - q[0]);
      below = below && x <= tolerance;
      above = above && x >= -tolerance;
    }
    if (below || above) return true;
  }
  // Wholly beyond a face plane of the hull, or on it (a lamp's housing
  // rising from the lamp's edge, a box's side from its top's).
  for (size_t k = 0; k < s.plane_count; ++k) {
    const Plane& f = s.planes[k];
    bool beyond = true;
    for (const glm::dvec3& p : q) beyond = beyond && glm::dot(f.n, p) - f.d >= -tolerance;
    if (beyond) return true;
  }
  return false;
}

// Whether the box lies wholly outside the hull: outside its own bounds, or
// beyond one of its face planes.
bool BoxOutOfShaft(const Shaft& s, const glm::vec3& lo, const glm::vec3& hi, double tolerance) {
  for (int k = 0; k < 3; ++k)
    if (static_cast<double>(lo[k]) > s.hi[k] + tolerance || static_cast<double>(hi[k]) < s.lo[k] - tolerance)
      return true;
  for (size_t k = 0; k < s.plane_count; ++k) {
    const Plane& f = s.planes[k];
    double nearest = 0.0;  // min of n . x over the box
    for (int c = 0; c < 3; ++c) nearest += f.n[c] * static_cast<double>(f.n[c] > 0.0 ? lo[c] : hi[c]);
    if (nearest - f.d > tolerance) return true;
  }
  return false;
}

}  // namespace

bool ShaftIsClear(const Hierarchy& hierarchy, uint32_t a, uint32_t b, float tolerance_m, Across across) {
  const double tolerance = static_cast<double>(tolerance_m);
  std::array<glm::vec3, 4> ca, cb;
  const int na = hierarchy.Corners(a, ca), nb = hierarchy.Corners(b, cb);
  std::array<glm::dvec3, 4> pa, pb;
  Shaft s;
  for (int i = 0; i < na; ++i) pa[static_cast<size_t>(i)] = glm::dvec3(ca[static_cast<size_t>(i)]);
  for (int i = 0; i < nb; ++i) pb[static_cast<size_t>(i)] = glm::dvec3(cb[static_cast<size_t>(i)]);
  const std::span<const glm::dvec3> sa(pa.data(), static_cast<size_t>(na)), sb(pb.data(), static_cast<size_t>(nb));

  // An element across the other's plane: its visibility samples may fall
  // behind that plane (TransferEvaluator redraws them only a few times),
  // and their rays then meet the other's own polygon, which the shaft
  // leaves out. Not proven, so that a proof never changes what the rays
  // would give (the Cornell box's floor elements under a box's face).
  auto straddles = [&](std::span<const glm::dvec3> x, std::span<const glm::dvec3> plane) {
    const glm::dvec3 n = glm::cross(plane[1] - plane[0], plane[2] - plane[0]);
    const double len = glm::length(n);
    if (!(len > 0.0)) return true;
    bool front = false, back = false;
    for (const glm::dvec3& p : x) {
      const double h = glm::dot(n, p - plane[0]) / len;
      front = front || h > tolerance;
      back = back || h < -tolerance;
    }
    return front && back;
  };
  if (across == Across::kRefuse && (straddles(sa, sb) || straddles(sb, sa))) return false;

  for (const glm::dvec3& p : sa) s.points[s.point_count++] = p;
  for (const glm::dvec3& p : sb) s.points[s.point_count++] = p;
  s.lo = s.hi = s.points[0];
  for (const glm::dvec3& p : s.hull()) s.lo = glm::min(s.lo, p), s.hi = glm::max(s.hi, p);
  // Faces found to within a rounding's slack of the corners' own size.
  const double size = glm::length(s.hi - s.lo);
  if (!(size > 0.0)) return false;
  const double slack = 1e-9 * size;
  AddIfFace(s, pa[0], pa[1], pa[2], slack);
  AddIfFace(s, pb[0], pb[1], pb[2], slack);
  AddSides(s, sa, sb, slack);
  AddSides(s, sb, sa, slack);

  const uint32_t own_a = hierarchy.polygon_of(a), own_b = hierarchy.polygon_of(b);
  std::array<uint32_t, 128> stack;
  size_t top = 0;
  stack[top++] = 0;  // the root cluster
  std::array<glm::vec3, 4> cq;
  std::array<glm::dvec3, 4> q;
  while (top > 0) {
    const ClusterNode& c = hierarchy.cluster(stack[--top]);
    if (c.child_count == 0 || BoxOutOfShaft(s, c.lo, c.hi, tolerance)) continue;
    for (NodeId child : hierarchy.children(c)) {
      if (child.is_cluster()) {
        if (top == stack.size()) return false;  // deeper than any median split of 2^32 polygons: give up, cast rays
        stack[top++] = child.index();
        continue;
      }
      const uint32_t p = hierarchy.polygon_of(child.index());
      if (p == own_a || p == own_b) continue;
      const int n = hierarchy.Corners(p, cq);
      for (int i = 0; i < n; ++i) q[static_cast<size_t>(i)] = glm::dvec3(cq[static_cast<size_t>(i)]);
      if (!OutOfShaft(s, std::span<const glm::dvec3>(q.data(), static_cast<size_t>(n)), tolerance)) return false;
    }
  }
  return true;
}

}  // namespace hrad
