#include "scene/coplanar_overlaps.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "scene/polygon_cutting.h"

namespace hrad {

namespace {

using cutting::Clip;
using cutting::ClipLoop;
using cutting::CornersAs;
using cutting::Loop;
using cutting::LoopArea;
using cutting::Plane;
using cutting::PlaneOf;
using cutting::Small;

// B's edges as half-spaces holding B (B convex, wound about n).
struct EdgeSpace {
  glm::dvec3 m, p;
};
std::vector<EdgeSpace> InsideOf(const Loop& b, glm::dvec3 n) {
  std::vector<EdgeSpace> out;
  for (size_t i = 0; i < b.size(); ++i) out.push_back({glm::cross(n, b[(i + 1) % b.size()] - b[i]), b[i]});
  return out;
}

// The area of a and b's intersection (b convex, wound about n).
double OverlapArea(const Small& a, const Small& b, glm::dvec3 n) {
  Small rest = a, next;
  for (size_t e = 0; e < b.n && rest.n >= 3; ++e) {
    Clip(rest, glm::cross(n, b.v[(e + 1) % b.n] - b.v[e]), b.v[e], true, next);
    rest = next;
  }
  if (rest.n < 3) return 0.0;
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < rest.n; ++i) sum += glm::cross(rest.v[i], rest.v[(i + 1) % rest.n]);
  return 0.5 * std::abs(glm::dot(sum, n));
}

// `piece` less the convex `cutter`: convex pieces, each outside one of the
// cutter's edges and inside the ones before it.
void Subtract(const Loop& piece, const Loop& cutter, glm::dvec3 n, double min_area, std::vector<Loop>& out) {
  Loop rest = piece;
  for (const EdgeSpace& e : InsideOf(cutter, n)) {
    Loop outside = ClipLoop(rest, e.m, e.p, false);
    if (!outside.empty() && LoopArea(outside, n) > min_area) out.push_back(std::move(outside));
    rest = ClipLoop(rest, e.m, e.p, true);
    if (rest.empty()) return;
  }
}

// Rounded to the nearest step, so that the normals' usual components (0,
// +-1) are the middle of their step, never on its boundary where a
// rounding error of the corners would move them across; `shift` (in
// steps) moves the boundaries, for a second search.
uint64_t Quantize(double x, double step, double shift = 0.0) {
  return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x / step + 0.5 + shift)));
}

uint64_t Mix(uint64_t h, uint64_t v) {
  h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
  return h * 0xBF58476D1CE4E5B9ull;
}

// The overlapping pairs among `group` (polygons of one plane key) into
// `cuts` as (the one cut, its cutter). Candidates share a cell of a grid
// over the plane whose cells are about a polygon's median extent; a pair is
// looked at in the one cell that holds the low corner of their boxes'
// intersection.
struct Box {
  double lo[2], hi[2];
};

// Scratch kept across groups (a hall has hundreds of thousands of them).
struct GroupScratch {
  std::vector<Box> box;
  std::vector<Plane> plane;
  std::vector<double> extent;
  std::vector<std::pair<uint64_t, uint32_t>> in_cell;
};

// What the search looks for: planes within `tolerance` (overlaps), and
// up to `cover_gap` apart (covers, see coplanar_overlaps.h).
struct Reach {
  double tolerance, cover_gap;
};

// Members ia and ib of `group` overlap? Then into `cuts` as (the one cut,
// its cutter): of an overlap the larger is cut, of equal ones the later; of
// a cover the one behind, unless it emits.
void TestPair(const Scene& scene, const std::vector<uint32_t>& group, const GroupScratch& g, uint32_t ia, uint32_t ib,
              Reach reach, std::vector<std::pair<uint32_t, uint32_t>>& cuts) {
  const uint32_t pa_id = group[ia], pb_id = group[ib];
  const Plane& pa = g.plane[ia];
  const Plane& pb = g.plane[ib];
  const double gap = pb.d - pa.d;  // > 0: b in front of a
  if (glm::dot(pa.n, pb.n) < 1.0 - 5e-7 || std::abs(gap) > std::max(reach.tolerance, reach.cover_gap)) return;
  const double shared = OverlapArea(CornersAs<Small>(scene, pa_id), CornersAs<Small>(scene, pb_id), pa.n);
  // Neighbours whose shared edge the float rounding of their corners makes
  // cross a little share slivers of 1e-6 of their area (a lit scene's
  // leaves): not an overlap.
  if (!(shared > 1e-3 * std::min(pa.area, pb.area))) return;
  if (std::abs(gap) <= reach.tolerance) {
    const bool a_cut = pa.area > pb.area || (pa.area == pb.area && pa_id > pb_id);
    cuts.push_back(a_cut ? std::pair{pa_id, pb_id} : std::pair{pb_id, pa_id});
    return;
  }
  if (std::abs(gap) > kCoverGapShare * std::sqrt(shared)) return;
  const uint32_t behind = gap > 0.0 ? pa_id : pb_id, cover = gap > 0.0 ? pb_id : pa_id;
  if (scene.MaterialOf(behind).IsEmitter()) return;
  cuts.push_back({behind, cover});
}

bool BoxesOverlap(const Box& a, const Box& b, double tolerance) {
  return std::min(a.hi[0], b.hi[0]) - std::max(a.lo[0], b.lo[0]) > tolerance &&
         std::min(a.hi[1], b.hi[1]) - std::max(a.lo[1], b.lo[1]) > tolerance;
}

// The overlapping pairs among `group` (polygons of one plane key). A small
// group tries every pair; in a large one candidates share a cell of a grid
// over the plane whose cells are about a polygon's median extent, and a
// pair is looked at in the one cell that holds the low corner of their
// boxes' intersection.
void FindOverlaps(const Scene& scene, const std::vector<uint32_t>& group, Reach reach, GroupScratch& g,
                  std::vector<std::pair<uint32_t, uint32_t>>& cuts) {
  const double tolerance = reach.tolerance;
  const glm::dvec3 n0 = PlaneOf(scene, group[0]).n;
  const int drop = std::abs(n0.x) >= std::abs(n0.y) && std::abs(n0.x) >= std::abs(n0.z) ? 0
                   : std::abs(n0.y) >= std::abs(n0.z)                                    ? 1
                                                                                         : 2;
  const int u = (drop + 1) % 3, v = (drop + 2) % 3;
  g.box.resize(group.size());
  g.plane.resize(group.size());
  g.extent.clear();
  for (size_t i = 0; i < group.size(); ++i) {
    g.plane[i] = PlaneOf(scene, group[i]);
    constexpr double kInf = std::numeric_limits<double>::infinity();
    Box b{{kInf, kInf}, {-kInf, -kInf}};
    const std::array<glm::vec3, 4> corners = scene.Corners(group[i]);
    for (const glm::vec3& x : corners)  // a triangle's fourth corner repeats its third
      for (int k = 0; k < 2; ++k) {
        const double c = static_cast<double>(x[k == 0 ? u : v]);
        b.lo[k] = std::min(b.lo[k], c), b.hi[k] = std::max(b.hi[k], c);
      }
    g.box[i] = b;
    g.extent.push_back(std::max(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1]));
  }
  constexpr size_t kSmallGroup = 32;
  if (group.size() <= kSmallGroup) {
    for (uint32_t i = 0; i < group.size(); ++i)
      for (uint32_t j = i + 1; j < group.size(); ++j)
        if (BoxesOverlap(g.box[i], g.box[j], tolerance)) TestPair(scene, group, g, i, j, reach, cuts);
    return;
  }
  std::nth_element(g.extent.begin(), g.extent.begin() + static_cast<long>(g.extent.size() / 2), g.extent.end());
  const double cell = std::max(g.extent[g.extent.size() / 2], 16.0 * tolerance);
  auto cell_of = [&](double x) { return static_cast<int64_t>(std::floor(x / cell)); };
  // A cell's key: its two coordinates packed, so that no two cells share one
  // (a hashed key once did, and paired polygons with themselves).
  auto cell_key = [](int64_t x, int64_t y) {
    return static_cast<uint64_t>(static_cast<uint32_t>(x)) << 32 | static_cast<uint32_t>(y);
  };
  // (cell key, member) for every cell a member's box covers (a box wider
  // than 64 cells a side is listed in 64 x 64 of its cells' rows and
  // columns clamped: rare, and such a polygon is cut by few).
  g.in_cell.clear();
  for (uint32_t i = 0; i < group.size(); ++i) {
    const int64_t x0 = cell_of(g.box[i].lo[0]), x1 = std::min(cell_of(g.box[i].hi[0]), x0 + 63);
    const int64_t y0 = cell_of(g.box[i].lo[1]), y1 = std::min(cell_of(g.box[i].hi[1]), y0 + 63);
    for (int64_t x = x0; x <= x1; ++x)
      for (int64_t y = y0; y <= y1; ++y) g.in_cell.push_back({cell_key(x, y), i});
  }
  std::sort(g.in_cell.begin(), g.in_cell.end());
  for (size_t begin = 0; begin < g.in_cell.size();) {
    size_t end = begin;
    while (end < g.in_cell.size() && g.in_cell[end].first == g.in_cell[begin].first) ++end;
    for (size_t i = begin; i < end; ++i)
      for (size_t j = i + 1; j < end; ++j) {
        const uint32_t ia = g.in_cell[i].second, ib = g.in_cell[j].second;
        if (ia == ib) continue;
        const Box& a = g.box[ia];
        const Box& b = g.box[ib];
        if (!BoxesOverlap(a, b, tolerance)) continue;
        // Once: in the cell of the intersection's low corner (clamped as above).
        const double lo0 = std::max(a.lo[0], b.lo[0]), lo1 = std::max(a.lo[1], b.lo[1]);
        const int64_t cx = std::min(cell_of(lo0), std::min(cell_of(a.lo[0]) + 63, cell_of(b.lo[0]) + 63));
        const int64_t cy = std::min(cell_of(lo1), std::min(cell_of(a.lo[1]) + 63, cell_of(b.lo[1]) + 63));
        if (cell_key(cx, cy) != g.in_cell[begin].first) continue;
        TestPair(scene, group, g, ia, ib, reach, cuts);
      }
    begin = end;
  }
}

}  // namespace

CoplanarOverlapReport ResolveCoplanarOverlaps(Scene& scene, double tolerance) {
  CoplanarOverlapReport report;
  const size_t count = scene.polygon_count();
  if (count < 2 || !(tolerance > 0.0)) return report;
  // Polygons sorted by a 32-bit key of their quantised plane (normal to
  // 1e-3, offset to 4x the reach) above their id: 8 bytes a polygon. Twice,
  // the offsets' steps shifted by half a step the second time, so that two
  // planes within the reach share a key in one of them at least; keys that
  // collide only cost candidates.
  std::vector<uint64_t> keyed(count);
  // The covers' reach: kCoverGapShare of the median polygon's size (its
  // area's bits, which order as the areas do, in `keyed` first).
  for (size_t p = 0; p < count; ++p) {
    const double area = std::max(0.0, PlaneOf(scene, p).area);
    std::memcpy(&keyed[p], &area, sizeof area);
  }
  std::nth_element(keyed.begin(), keyed.begin() + static_cast<long>(count / 2), keyed.end());
  double median_area = 0.0;
  std::memcpy(&median_area, &keyed[count / 2], sizeof median_area);
  const Reach reach{tolerance, kCoverGapShare * std::sqrt(median_area)};
  const double step = 4.0 * std::max(reach.tolerance, reach.cover_gap);
  std::vector<std::pair<uint32_t, uint32_t>> cuts;  // (cut, cutter)
  std::vector<uint32_t> group;
  GroupScratch scratch;
  for (const double shift : {0.0, 0.5}) {
    for (size_t p = 0; p < count; ++p) {
      const Plane pl = PlaneOf(scene, p);
      const uint64_t key = Mix(Mix(Mix(Quantize(pl.n.x, 1e-3), Quantize(pl.n.y, 1e-3)), Quantize(pl.n.z, 1e-3)),
                               Quantize(pl.d, step, shift));
      keyed[p] = (key >> 32) << 32 | p;
    }
    std::sort(keyed.begin(), keyed.end());
    for (size_t begin = 0; begin < count;) {
      size_t end = begin;
      while (end < count && keyed[end] >> 32 == keyed[begin] >> 32) ++end;
      if (end - begin >= 2) {
        group.clear();
        for (size_t i = begin; i < end; ++i) group.push_back(static_cast<uint32_t>(keyed[i] & 0xFFFFFFFFu));
        FindOverlaps(scene, group, reach, scratch, cuts);
      }
      begin = end;
    }
  }
  if (cuts.empty()) return report;
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());  // found by both searches
  report.pairs = cuts.size();
  for (const auto& [cut, cutter] : cuts)
    if (std::abs(PlaneOf(scene, cut).d - PlaneOf(scene, cutter).d) > tolerance) ++report.covers;
  // Cut each polygon by all its cutters; what is left replaces it.
  constexpr double kMinAreaShare = 1e-9;
  std::vector<cutting::CutPolygon> cut_polygons;
  for (size_t begin = 0; begin < cuts.size();) {
    const uint32_t p = cuts[begin].first;
    size_t end = begin;
    std::vector<Loop> pieces{CornersAs<Loop>(scene, p)};
    const Plane plane = PlaneOf(scene, p);
    const double min_area = kMinAreaShare * plane.area;
    bool by_cover = false;
    for (; end < cuts.size() && cuts[end].first == p; ++end) {
      by_cover = by_cover || std::abs(plane.d - PlaneOf(scene, cuts[end].second).d) > tolerance;
      const Loop cutter = CornersAs<Loop>(scene, cuts[end].second);
      std::vector<Loop> next;
      for (const Loop& piece : pieces) Subtract(piece, cutter, plane.n, min_area, next);
      pieces = std::move(next);
    }
    cut_polygons.push_back({p, std::move(pieces)});
    if (by_cover) ++report.cut_by_cover;
    begin = end;
  }
  report.cut = cut_polygons.size();
  report.pieces = cutting::ReplaceByPieces(scene, cut_polygons, kMinAreaShare);
  return report;
}

}  // namespace hrad
