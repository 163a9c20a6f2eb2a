#include "scene/pierced_polygons.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "scene/polygon_cutting.h"
#include "util/parallel.h"

namespace hrad {

namespace {

using cutting::Loop;
using cutting::Plane;
using cutting::Small;

// The share of a polygon's line across a plane that the polygons in that
// plane must cover for it to be cut there (see the header), and the least
// share of its area a piece cut off must have.
constexpr double kBarrierShare = 0.5;
constexpr double kMinPieceShare = 1e-3;

struct Box {
  float lo[3], hi[3];
};

Box BoxOf(const std::array<glm::vec3, 4>& corners) {
  Box b{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  for (const glm::vec3& c : corners)  // a triangle's fourth corner repeats its third
    for (int k = 0; k < 3; ++k) b.lo[k] = std::min(b.lo[k], c[k]), b.hi[k] = std::max(b.hi[k], c[k]);
  return b;
}
Box BoxOf(const Scene& s, size_t p) { return BoxOf(s.Corners(p)); }

Box Grown(Box b, float by) {
  for (int k = 0; k < 3; ++k) b.lo[k] -= by, b.hi[k] += by;
  return b;
}

bool Meet(const Box& a, const Box& b) {
  bool meet = true;
  for (int k = 0; k < 3; ++k) meet = meet && a.lo[k] <= b.hi[k] && b.lo[k] <= a.hi[k];
  return meet;
}

// A bounding-volume hierarchy over the polygons' boxes, for the pairs whose
// boxes meet. A node is a leaf over ids[first, first + count) when count
// > 0, else its children are nodes first and first + 1.
struct Node {
  Box box;
  uint32_t first = 0, count = 0;
};

class BoxTree {
 public:
  explicit BoxTree(const Scene& s) {
    const size_t n = s.polygon_count();
    ids_.resize(n);
    std::vector<glm::vec3> centre(n);
    for (size_t p = 0; p < n; ++p) {
      ids_[p] = static_cast<uint32_t>(p);
      const Box b = BoxOf(s, p);
      centre[p] = 0.5f * (glm::vec3(b.lo[0], b.lo[1], b.lo[2]) + glm::vec3(b.hi[0], b.hi[1], b.hi[2]));
    }
    nodes_.reserve(n / 2 + 1);
    nodes_.push_back({{}, 0, static_cast<uint32_t>(n)});
    // Median splits on the centres' longest axis, breadth first.
    for (size_t i = 0; i < nodes_.size(); ++i) {
      const uint32_t first = nodes_[i].first, count = nodes_[i].count;
      if (count <= kLeafSize) continue;
      glm::vec3 lo(INFINITY), hi(-INFINITY);
      for (uint32_t k = first; k < first + count; ++k) lo = glm::min(lo, centre[ids_[k]]), hi = glm::max(hi, centre[ids_[k]]);
      const glm::vec3 extent = hi - lo;
      const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
      const uint32_t half = count / 2;
      std::nth_element(ids_.begin() + first, ids_.begin() + first + half, ids_.begin() + first + count,
                       [&](uint32_t a, uint32_t b) { return centre[a][axis] < centre[b][axis]; });
      nodes_[i] = {{}, static_cast<uint32_t>(nodes_.size()), 0};
      nodes_.push_back({{}, first, half});
      nodes_.push_back({{}, first + half, count - half});
    }
    // Boxes bottom up: children come after their parent.
    for (size_t i = nodes_.size(); i-- > 0;) {
      Node& node = nodes_[i];
      node.box = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
      auto grow = [&](const Box& b) {
        for (int k = 0; k < 3; ++k) node.box.lo[k] = std::min(node.box.lo[k], b.lo[k]), node.box.hi[k] = std::max(node.box.hi[k], b.hi[k]);
      };
      if (node.count > 0) {
        for (uint32_t k = node.first; k < node.first + node.count; ++k) grow(BoxOf(s, ids_[k]));
      } else {
        grow(nodes_[node.first].box);
        grow(nodes_[node.first + 1].box);
      }
    }
  }

  // Calls visit(id) for every polygon whose leaf's box meets `box`.
  template <typename Visit>
  void ForEachNear(const Box& box, Visit&& visit) const {
    if (nodes_.empty() || ids_.empty()) return;
    std::array<uint32_t, 128> stack;
    size_t top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (!Meet(node.box, box)) continue;
      if (node.count > 0) {
        for (uint32_t k = node.first; k < node.first + node.count; ++k) visit(ids_[k]);
      } else {
        stack[top++] = node.first;
        stack[top++] = node.first + 1;
      }
    }
  }

  // The leaves, and the box and polygons of one.
  std::vector<uint32_t> Leaves() const {
    std::vector<uint32_t> out;
    for (uint32_t i = 0; i < nodes_.size(); ++i)
      if (nodes_[i].count > 0) out.push_back(i);
    return out;
  }
  const Box& box(uint32_t node) const { return nodes_[node].box; }
  std::span<const uint32_t> polygons(uint32_t node) const { return {ids_.data() + nodes_[node].first, nodes_[node].count}; }

 private:
  static constexpr uint32_t kLeafSize = 8;  // 11 bytes of nodes a polygon; 4 took 21 and no less time
  std::vector<uint32_t> ids_;
  std::vector<Node> nodes_;
};

// A plane with its normal made unique up to the tolerance: the largest
// component positive.
Plane Canonical(Plane p) {
  const glm::dvec3 a = glm::abs(p.n);
  const int k = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
  if (p.n[k] < 0.0) p.n = -p.n, p.d = -p.d;
  return p;
}

bool SamePlane(const Plane& a, const Plane& b, double tolerance) {
  return glm::dot(a.n, b.n) >= 1.0 - 5e-7 && std::abs(a.d - b.d) <= tolerance;
}

// Where a convex polygon crosses a plane: the segment [a, b] of its points
// on it; false where its corners are not beyond the plane on both sides by
// more than `tolerance`.
template <typename Poly>
bool CrossingSegment(const Poly& poly, const Plane& plane, double tolerance, glm::dvec3& a, glm::dvec3& b) {
  std::array<double, 12> dist{};
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < poly.size(); ++i) {
    dist[i] = glm::dot(plane.n, poly[i]) - plane.d;
    lo = std::min(lo, dist[i]), hi = std::max(hi, dist[i]);
  }
  if (!(hi > tolerance && lo < -tolerance)) return false;
  int found = 0;
  for (size_t i = 0; i < poly.size() && found < 2; ++i) {
    const size_t j = (i + 1) % poly.size();
    if ((dist[i] > 0.0) == (dist[j] > 0.0)) continue;
    const glm::dvec3 x = poly[i] + (dist[i] / (dist[i] - dist[j])) * (poly[j] - poly[i]);
    (found++ == 0 ? a : b) = x;
  }
  return found == 2;
}

// The part [t0, t1] of the segment a + t (b - a), t in [0, 1], that lies in
// the convex polygon q (in q's plane, grown by `tolerance`; n its front
// normal, about which it is wound); false if none.
bool ClipToPolygon(glm::dvec3 a, glm::dvec3 b, const Small& q, glm::dvec3 n, double tolerance, double& t0,
                   double& t1) {
  t0 = 0.0, t1 = 1.0;
  for (size_t e = 0; e < q.size(); ++e) {
    const glm::dvec3 edge = q[(e + 1) % q.size()] - q[e];
    const double len = glm::length(edge);
    if (!(len > 0.0)) continue;
    const glm::dvec3 inward = glm::cross(n, edge) / len;
    const double fa = glm::dot(inward, a - q[e]) + tolerance, fb = glm::dot(inward, b - q[e]) + tolerance;
    if (fa < 0.0 && fb < 0.0) return false;
    if (fa < 0.0) t0 = std::max(t0, fa / (fa - fb));
    if (fb < 0.0) t1 = std::min(t1, fa / (fa - fb));
  }
  return t1 > t0;
}

// A plane that other polygons lie in, where it crosses a polygon: the
// line's two ends and the parts of it those polygons cover, as parameters
// along it (unsorted, may overlap).
struct Barrier {
  Plane plane;
  glm::dvec3 a, b;
  std::vector<std::pair<double, double>> covered;
  double share = 0.0;  // of [a, b], the intervals' union
};

// The union of `covered` within [lo, hi], over hi - lo.
double CoveredShare(std::vector<std::pair<double, double>> covered, double lo, double hi) {
  if (!(hi > lo)) return 0.0;
  std::sort(covered.begin(), covered.end());
  double total = 0.0, reach = lo;
  for (const auto& [s, e] : covered) {
    const double from = std::max(s, reach), to = std::min(e, hi);
    if (to > from) total += to - from;
    reach = std::max(reach, std::min(e, hi));
  }
  return total / (hi - lo);
}

// False where p's corners surely do not lie beyond q's plane on both sides
// by `tolerance`: a float test with half the tolerance's slack, before the
// exact one in double (XL: 170 M candidate pairs, a few thousand cross).
bool MayCross(const std::array<glm::vec3, 4>& p, int p_corners, const std::array<glm::vec3, 4>& q, float tolerance) {
  // For a quad the diagonals' cross product, for a triangle (q[3] = q[2])
  // its edges'.
  const glm::vec3 n = glm::cross(q[2] - q[0], q[3] - q[1]);
  const float len = glm::length(n);
  if (!(len > 0.f)) return true;  // degenerate in float: the exact test decides
  float lo = INFINITY, hi = -INFINITY;
  for (int i = 0; i < p_corners; ++i) {
    const float d = glm::dot(n, p[static_cast<size_t>(i)] - q[0]);
    lo = std::min(lo, d), hi = std::max(hi, d);
  }
  const float slack = 0.5f * tolerance * len;
  return hi > slack && lo < -slack;
}

// A polygon near a leaf: its id, corners and box, fetched once for the
// leaf's polygons.
struct Near {
  uint32_t id;
  std::array<glm::vec3, 4> corners;
  Box box;
};

// The barriers across polygon p, those that cover kBarrierShare of their
// line or more, widest first, among the polygons `near` it.
std::vector<Barrier> BarriersAcross(const Scene& scene, const std::vector<Near>& near, uint32_t p, double tolerance) {
  std::vector<Barrier> barriers;
  const Small poly = cutting::CornersAs<Small>(scene, p);
  const std::array<glm::vec3, 4> corners = scene.Corners(p);
  const int corner_count = scene.VertexCount(p);
  const Box box = Grown(BoxOf(corners), static_cast<float>(tolerance));
  for (const Near& candidate : near) {
    const uint32_t q = candidate.id;
    if (q == p || !Meet(box, candidate.box) ||
        !MayCross(corners, corner_count, candidate.corners, static_cast<float>(tolerance)))
      continue;
    const Plane own = cutting::PlaneOf(scene, q);
    if (!(own.area > 0.0)) continue;
    glm::dvec3 a(0.0), b(0.0);
    if (!CrossingSegment(poly, own, tolerance, a, b)) continue;
    double t0, t1;
    if (!ClipToPolygon(a, b, cutting::CornersAs<Small>(scene, q), own.n, tolerance, t0, t1)) continue;
    const Plane plane = Canonical(own);  // q's twin facing the other way is the same barrier
    for (Barrier& barrier : barriers) {
      if (!SamePlane(barrier.plane, plane, tolerance)) continue;
      // The same line (up to rounding): q's part as parameters along it.
      const glm::dvec3 dir = barrier.b - barrier.a;
      const double len2 = glm::dot(dir, dir);
      auto along = [&](glm::dvec3 x) { return glm::dot(x - barrier.a, dir) / len2; };
      const double s0 = along(a + t0 * (b - a)), s1 = along(a + t1 * (b - a));
      barrier.covered.push_back({std::min(s0, s1), std::max(s0, s1)});
      continue;
    }
    barriers.push_back({plane, a, b, {{t0, t1}}, 0.0});
  }
  std::erase_if(barriers, [](Barrier& barrier) {
    barrier.share = CoveredShare(barrier.covered, 0.0, 1.0);
    return barrier.share < kBarrierShare;
  });
  std::sort(barriers.begin(), barriers.end(), [](const Barrier& x, const Barrier& y) { return x.share > y.share; });
  return barriers;
}

// Cuts `pieces` along each barrier, where the barrier covers
// kBarrierShare of the piece's own line and both sides keep
// kMinPieceShare of the polygon's area. Returns the barriers applied.
size_t CutAlong(const std::vector<Barrier>& barriers, double polygon_area, glm::dvec3 n, double tolerance,
                std::vector<Loop>& pieces) {
  size_t applied = 0;
  const double min_area = kMinPieceShare * polygon_area;
  for (const Barrier& barrier : barriers) {
    bool used = false;
    std::vector<Loop> next;
    for (Loop& piece : pieces) {
      glm::dvec3 a(0.0), b(0.0);
      Loop front, back;
      if (CrossingSegment(piece, barrier.plane, tolerance, a, b)) {
        const glm::dvec3 dir = barrier.b - barrier.a;
        const double len2 = glm::dot(dir, dir);
        const double s0 = glm::dot(a - barrier.a, dir) / len2, s1 = glm::dot(b - barrier.a, dir) / len2;
        if (CoveredShare(barrier.covered, std::min(s0, s1), std::max(s0, s1)) >= kBarrierShare) {
          const glm::dvec3 on_plane = barrier.plane.d * barrier.plane.n;
          front = cutting::ClipLoop(piece, barrier.plane.n, on_plane, true);
          back = cutting::ClipLoop(piece, barrier.plane.n, on_plane, false);
        }
      }
      if (!front.empty() && !back.empty() && cutting::LoopArea(front, n) >= min_area &&
          cutting::LoopArea(back, n) >= min_area) {
        next.push_back(std::move(front));
        next.push_back(std::move(back));
        used = true;
      } else {
        next.push_back(std::move(piece));
      }
    }
    pieces = std::move(next);
    applied += used ? 1 : 0;
  }
  return applied;
}

}  // namespace

PiercedPolygonReport CutPiercedPolygons(Scene& scene, double tolerance) {
  PiercedPolygonReport report;
  const size_t count = scene.polygon_count();
  if (count < 2 || !(tolerance > 0.0)) return report;
  std::vector<cutting::CutPolygon> cuts;
  std::vector<size_t> planes_applied;
  {
    const BoxTree tree(scene);
    const std::vector<uint32_t> leaves = tree.Leaves();
    // One query of the tree a leaf, for its polygons together; one slot a
    // chunk of leaves, sorted by polygon at the end, so that the cuts come
    // out in polygon order whatever the threads' timing.
    constexpr size_t kGrain = 256;
    std::vector<std::vector<cutting::CutPolygon>> chunk_cuts((leaves.size() + kGrain - 1) / kGrain);
    std::vector<size_t> chunk_planes(chunk_cuts.size(), 0);
    ThreadPool::Default().ParallelFor(leaves.size(), kGrain, [&](size_t begin, size_t end) {
      std::vector<Near> near;
      for (size_t l = begin; l < end; ++l) {
        near.clear();
        tree.ForEachNear(Grown(tree.box(leaves[l]), static_cast<float>(tolerance)), [&](uint32_t q) {
          const std::array<glm::vec3, 4> corners = scene.Corners(q);
          near.push_back({q, corners, BoxOf(corners)});
        });
        for (const uint32_t p : tree.polygons(leaves[l])) {
          const std::vector<Barrier> barriers = BarriersAcross(scene, near, p, tolerance);
          if (barriers.empty()) continue;
          const Plane plane = cutting::PlaneOf(scene, p);
          std::vector<Loop> pieces{cutting::CornersAs<Loop>(scene, p)};
          const size_t applied = CutAlong(barriers, plane.area, plane.n, tolerance, pieces);
          if (applied == 0) continue;
          chunk_planes[begin / kGrain] += applied;
          chunk_cuts[begin / kGrain].push_back({p, std::move(pieces)});
        }
      }
    });
    for (size_t c = 0; c < chunk_cuts.size(); ++c) {
      report.planes += chunk_planes[c];
      for (cutting::CutPolygon& cut : chunk_cuts[c]) cuts.push_back(std::move(cut));
    }
    std::sort(cuts.begin(), cuts.end(),
              [](const cutting::CutPolygon& a, const cutting::CutPolygon& b) { return a.polygon < b.polygon; });
  }
  report.pierced = cuts.size();
  report.pieces = cutting::ReplaceByPieces(scene, cuts, 1e-9);
  return report;
}

}  // namespace hrad
