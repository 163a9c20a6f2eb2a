#include "visibility/visibility.h"

#include <gtest/gtest.h>

#include "geometry/polygon.h"

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "util/parallel.h"
#include "util/progress.h"
#include "util/random.h"

namespace hrad {
namespace {

using glm::vec3;

// An axis-aligned rectangle as one quad, corners counter-clockwise seen from
// the side `normal_sign` points to along `axis`.
uint32_t AddRect(Scene& s, int axis, float at, glm::vec2 lo, glm::vec2 hi, uint32_t material = 0) {
  auto point = [&](float a, float b) {
    vec3 p;
    p[axis] = at;
    p[(axis + 1) % 3] = a;
    p[(axis + 2) % 3] = b;
    return s.AddVertex(p);
  };
  uint32_t a = point(lo.x, lo.y), b = point(hi.x, lo.y), c = point(hi.x, hi.y), d = point(lo.x, hi.y);
  s.AddQuad(a, b, c, d, material);
  return static_cast<uint32_t>(s.polygon_count() - 1);
}

Scene WithMaterial() {
  Scene s;
  s.AddMaterial(Material{});
  return s;
}

// A uniform random point on polygon p, a triangle or a parallelogram (all
// quads here are). v0 + a e1 + b e2 keeps points on an axis-aligned polygon
// exactly in its plane, as a careful sampler would.
vec3 PointOn(const Scene& s, size_t p, Rng& rng) {
  const auto& idx = s.polygons[p];
  vec3 v0 = s.positions[idx[0]], v1 = s.positions[idx[1]], v2 = s.positions[idx[2]], v3 = s.positions[idx[3]];
  float a = rng.Range(0.02f, 0.98f), b = rng.Range(0.02f, 0.98f);
  if (!s.IsQuad(p)) {
    if (a + b > 1.f) a = 1.f - a, b = 1.f - b;
    return v0 + a * (v1 - v0) + b * (v2 - v0);
  }
  return v0 + a * (v1 - v0) + b * (v3 - v0);
}

class VisibilityTest : public ::testing::Test {
 protected:
  std::unique_ptr<Visibility> Build(const Scene& scene, VisibilityOptions options = {}) {
    options.pool = &pool_;
    auto v = Visibility::Build(scene, options);
    EXPECT_TRUE(v.ok()) << v.status().message();
    return v.ok() ? std::move(v).value() : nullptr;
  }
  std::vector<uint8_t> Test(const Visibility& v, const std::vector<Segment>& segments) {
    std::vector<uint8_t> visible(segments.size(), 2);
    v.TestSegments(segments, visible);
    return visible;
  }
  static size_t Count(const std::vector<uint8_t>& visible, uint8_t value) {
    return static_cast<size_t>(std::count(visible.begin(), visible.end(), value));
  }

  ThreadPool pool_{4};
};

TEST_F(VisibilityTest, OccluderBlocksAndSegmentBesideItPasses) {
  Scene s = WithMaterial();
  AddRect(s, 2, 0.f, {-1, -1}, {1, 1});
  s.AddVertex({-3, -3, -3});
  s.AddVertex({3, 3, 3});
  auto v = Build(s);
  ASSERT_TRUE(v);
  auto visible = Test(*v, {{{0, 0, -1}, {0, 0, 1}},
                           {{0.9f, -0.9f, 2}, {-0.9f, 0.9f, -2}},
                           {{1.5f, 0, -1}, {1.5f, 0, 1}},
                           {{0, 0, 0.5f}, {0, 0, 2}}});
  EXPECT_EQ(visible, (std::vector<uint8_t>{0, 0, 1, 1}));
  EXPECT_EQ(v->nonfinite_queries(), 0u);
  EXPECT_GT(v->bytes(), 0u);
}

// Floor and wall meeting at a right angle along a shared edge, at scales from
// 1 cm to 10 km, axis-aligned and rotated off the axes and origin: segments
// between points on the two (close to the edge, and far from it) must not be
// blocked by the polygons they start and end on.
// Not asked: rotated segments that graze a surface at under ~1e-2 rad (points
// near the edge but far apart along it). The along-segment offset lifts such an
// end off its plane by offset * sin(angle), below the float rounding of the
// point itself, and they can be reported blocked (see visibility.h).
class SharedEdgeTest : public VisibilityTest, public ::testing::WithParamInterface<std::tuple<float, bool>> {};

TEST_P(SharedEdgeTest, PointsOnNeighboursSeeEachOther) {
  const auto [size, rotated] = GetParam();
  const glm::quat rotation = rotated ? glm::angleAxis(0.7f, glm::normalize(vec3(1, 2, 3))) : glm::quat(1, 0, 0, 0);
  const vec3 shift = rotated ? size * vec3(0.3f, -0.2f, 0.7f) : vec3(0);
  auto place = [&](vec3 p) { return rotation * p + shift; };

  // Floor z = 0 and wall x = 0, sharing the edge x = z = 0, y in [0, size].
  Scene s = WithMaterial();
  uint32_t f0 = s.AddVertex(place({0, 0, 0})), f1 = s.AddVertex(place({size, 0, 0}));
  uint32_t f2 = s.AddVertex(place({size, size, 0})), f3 = s.AddVertex(place({0, size, 0}));
  uint32_t w1 = s.AddVertex(place({0, 0, size})), w2 = s.AddVertex(place({0, size, size}));
  s.AddQuad(f0, f1, f2, f3, 0);
  s.AddQuad(f0, f3, w2, w1, 0);
  auto v = Build(s);
  ASSERT_TRUE(v);

  Rng rng(7);
  std::vector<Segment> segments;
  for (float distance : {1e-4f, 1e-4f * size, 1e-3f * size, 1e-2f * size, 0.5f * size}) {
    if (distance >= size) continue;
    for (int i = 0; i < 500; ++i) {
      float y0 = rng.Range(0.05f, 0.95f) * size, y1 = rng.Range(0.05f, 0.95f) * size;
      // Across the corner at one y; along it only where the angle to the
      // surfaces stays above ~1e-2 rad.
      if (i % 2 || distance < 1e-2f * size) y1 = y0;
      segments.push_back({place({distance, y0, 0}), place({0, y1, distance})});
    }
  }
  auto visible = Test(*v, segments);
  EXPECT_EQ(Count(visible, 0), 0u) << "size " << size << (rotated ? " rotated" : "");
}

INSTANTIATE_TEST_SUITE_P(Scales, SharedEdgeTest,
                         ::testing::Combine(::testing::Values(1e-2f, 1e-1f, 1.f, 1e1f, 1e2f, 1e3f, 1e4f),
                                            ::testing::Bool()));

// A closed unit box, its floor two triangles: points on a floor triangle and
// on the quads of the other faces see each other (the box is convex).
TEST_F(VisibilityTest, TriangleAndQuadInClosedBoxSeeEachOther) {
  Scene s = WithMaterial();
  uint32_t c[8];
  for (int i = 0; i < 8; ++i) c[i] = s.AddVertex(vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  s.AddTriangle(c[0], c[2], c[3], 0);  // floor z = 0, facing in (+z)
  s.AddTriangle(c[0], c[3], c[1], 0);
  s.AddQuad(c[4], c[5], c[7], c[6], 0);  // ceiling
  s.AddQuad(c[0], c[1], c[5], c[4], 0);  // y = 0
  s.AddQuad(c[2], c[6], c[7], c[3], 0);  // y = 1
  s.AddQuad(c[0], c[4], c[6], c[2], 0);  // x = 0
  s.AddQuad(c[1], c[3], c[7], c[5], 0);  // x = 1
  auto v = Build(s);
  ASSERT_TRUE(v);

  Rng rng(3);
  std::vector<Segment> segments;
  for (int i = 0; i < 20000; ++i) {
    size_t tri = rng.Below(2), quad = 2 + rng.Below(5);
    segments.push_back({PointOn(s, tri, rng), PointOn(s, quad, rng)});
  }
  auto visible = Test(*v, segments);
  EXPECT_EQ(Count(visible, 0), 0u);
  // And from inside to outside the box, everything is blocked.
  std::vector<Segment> out;
  for (int i = 0; i < 1000; ++i) {
    vec3 inside(rng.Range(0.1f, 0.9f), rng.Range(0.1f, 0.9f), rng.Range(0.1f, 0.9f));
    out.push_back({inside, inside + 3.f * glm::normalize(vec3(rng.Range(-1, 1), rng.Range(-1, 1), rng.Range(-1, 1)))});
  }
  EXPECT_EQ(Count(Test(*v, out), 1), 0u);
}

// Rays aimed exactly at the shared edges and vertices of a tiled wall must be
// blocked: no light leaks through the cracks between neighbouring polygons.
// Embree's robust (Pluecker) test is watertight along edges; exactly through a
// shared vertex it still lets about 1 ray in 700 through (without
// RTC_SCENE_FLAG_ROBUST: a quarter of the rays, edges included).
TEST_F(VisibilityTest, TiledWallIsWatertight) {
  Scene s = WithMaterial();
  constexpr int kTiles = 8;
  std::vector<uint32_t> grid;
  for (int j = 0; j <= kTiles; ++j)
    for (int i = 0; i <= kTiles; ++i) grid.push_back(s.AddVertex(vec3(0.37f * static_cast<float>(i), 0.29f * static_cast<float>(j), 0.f)));
  auto at = [&](int i, int j) { return grid[static_cast<size_t>(j * (kTiles + 1) + i)]; };
  for (int j = 0; j < kTiles; ++j) {
    for (int i = 0; i < kTiles; ++i) {
      if ((i + j) % 2) {
        s.AddQuad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1), 0);
      } else {  // a mix of quads and triangles meeting along edges
        s.AddTriangle(at(i, j), at(i + 1, j), at(i + 1, j + 1), 0);
        s.AddTriangle(at(i, j), at(i + 1, j + 1), at(i, j + 1), 0);
      }
    }
  }
  auto v = Build(s);
  ASSERT_TRUE(v);
  Rng rng(11);
  std::vector<Segment> on_vertices, on_edges;
  for (int n = 0; n < 30000; ++n) {
    int i = 1 + static_cast<int>(rng.Below(kTiles - 1)), j = 1 + static_cast<int>(rng.Below(kTiles - 1));
    vec3 target = s.positions[at(i, j)];
    if (n % 3 == 1) target.x += rng.Uniform() * 0.37f;  // on a horizontal edge
    if (n % 3 == 2) target.y += rng.Uniform() * 0.29f;  // on a vertical edge
    if (n % 3 == 0 && i + j > kTiles) target += vec3(0.37f, 0.29f, 0) * rng.Uniform();  // on a diagonal
    vec3 from(rng.Range(-2, 5), rng.Range(-2, 5), rng.Range(0.5f, 3.f));
    Segment seg{from, from + 2.f * (target - from)};
    (n % 3 == 0 && i + j <= kTiles ? on_vertices : on_edges).push_back(seg);
  }
  EXPECT_EQ(Count(Test(*v, on_edges), 1), 0u);
  EXPECT_LT(Count(Test(*v, on_vertices), 1), on_vertices.size() / 100);
}

TEST_F(VisibilityTest, NonFiniteSegmentsAreOccludedAndCounted) {
  Scene s = WithMaterial();
  AddRect(s, 2, 0.f, {-1, -1}, {1, 1});
  auto v = Build(s);
  ASSERT_TRUE(v);
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), INFINITY, -INFINITY};
  std::vector<Segment> segments;
  for (float b : bad) {
    for (int c = 0; c < 6; ++c) {
      Segment seg{{3, 3, -1}, {3, 3, 1}};
      (c < 3 ? seg.from : seg.to)[c % 3] = b;
      segments.push_back(seg);
    }
  }
  segments.push_back({{3, 3, -1}, {3, 3, 1}});  // a good one among them
  auto visible = Test(*v, segments);
  EXPECT_EQ(Count(visible, 0), segments.size() - 1);
  EXPECT_EQ(visible.back(), 1);
  EXPECT_EQ(v->nonfinite_queries(), segments.size() - 1);

  std::vector<uint8_t> serial(segments.size());
  v->TestSegmentsSerial(segments, serial);
  EXPECT_EQ(serial, visible);
  EXPECT_EQ(v->nonfinite_queries(), 2 * (segments.size() - 1));

  std::vector<Ray> rays = {{{0, 0, 1}, {0, 0, bad[0]}}, {{bad[1], 0, 1}, {0, 0, -1}}, {{0, 0, 1}, {0, 0, -1}, bad[0]}};
  std::vector<Hit> hits(rays.size());
  v->Intersect(rays, hits);
  for (const Hit& h : hits) EXPECT_FALSE(h.hit());
  EXPECT_EQ(v->nonfinite_queries(), 2 * (segments.size() - 1) + rays.size());
}

// Random boxes in a unit cube, random segments: the threaded and serial forms
// agree exactly, and so do two runs.
TEST_F(VisibilityTest, ThreadedAndSerialAgreeAndAreDeterministic) {
  Scene s = WithMaterial();
  Rng rng(5);
  for (int b = 0; b < 300; ++b) {
    vec3 lo(rng.Uniform(), rng.Uniform(), rng.Uniform());
    vec3 hi = lo + vec3(rng.Range(0.01f, 0.1f), rng.Range(0.01f, 0.1f), rng.Range(0.01f, 0.1f));
    for (int axis = 0; axis < 3; ++axis) {
      int a = (axis + 1) % 3, c = (axis + 2) % 3;
      AddRect(s, axis, lo[axis], {lo[a], lo[c]}, {hi[a], hi[c]});
      AddRect(s, axis, hi[axis], {lo[a], lo[c]}, {hi[a], hi[c]});
    }
  }
  auto v = Build(s);
  ASSERT_TRUE(v);
  std::vector<Segment> segments;
  for (int i = 0; i < 100000; ++i) {
    size_t p = rng.Below(static_cast<uint32_t>(s.polygon_count()));
    size_t q = rng.Below(static_cast<uint32_t>(s.polygon_count()));
    segments.push_back({PointOn(s, p, rng), PointOn(s, q, rng)});
  }
  auto first = Test(*v, segments);
  auto second = Test(*v, segments);
  std::vector<uint8_t> serial(segments.size(), 2);
  v->TestSegmentsSerial(segments, serial);
  EXPECT_EQ(first, second);
  EXPECT_EQ(first, serial);
  EXPECT_EQ(Count(first, 2), 0u);
  // Not a degenerate case: both answers are common.
  EXPECT_GT(Count(first, 0), segments.size() / 20);
  EXPECT_GT(Count(first, 1), segments.size() / 20);
}

TEST_F(VisibilityTest, IntersectReturnsClosestPolygonAndDistance) {
  Scene s = WithMaterial();
  AddRect(s, 2, 0.f, {-1, -1}, {1, 1});  // polygon 0 at z = 0
  uint32_t a = s.AddVertex({-1, -1, 2}), b = s.AddVertex({1, -1, 2}), c = s.AddVertex({-1, 1, 2});
  s.AddTriangle(a, b, c, 0);  // polygon 1 at z = 2, covering x + y < 0
  auto v = Build(s);
  ASSERT_TRUE(v);
  std::vector<Ray> rays = {
      {{-0.5f, -0.5f, 5}, {0, 0, -2}},          // triangle first, at distance 3
      {{0.5f, 0.5f, 5}, {0, 0, -1}},            // beside the triangle: the quad at 5
      {{-0.5f, -0.5f, -1}, {0, 0, 1}},          // from below: the quad at 1
      {{-0.5f, -0.5f, -1}, {0, 0, 1}, 0.5f},    // stops short
      {{5, 5, 5}, {0, 0, -1}},                  // misses
  };
  std::vector<Hit> hits(rays.size());
  v->Intersect(rays, hits);
  EXPECT_EQ(hits[0].polygon, 1u);
  EXPECT_FLOAT_EQ(hits[0].t, 1.5f);
  EXPECT_EQ(hits[1].polygon, 0u);
  EXPECT_FLOAT_EQ(hits[1].t, 5.f);
  EXPECT_EQ(hits[2].polygon, 0u);
  EXPECT_FLOAT_EQ(hits[2].t, 1.f);
  EXPECT_FALSE(hits[3].hit());
  EXPECT_FALSE(hits[4].hit());
  EXPECT_EQ(v->nonfinite_queries(), 0u);
}

TEST_F(VisibilityTest, EmptySceneSeesEverything) {
  Scene s;
  auto v = Build(s);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->offset(), 0.f);
  auto visible = Test(*v, {{{0, 0, 0}, {1, 1, 1}}, {{0, 0, 0}, {0, 0, 0}}});
  EXPECT_EQ(visible, (std::vector<uint8_t>{1, 1}));
  std::vector<Hit> hits(1);
  v->Intersect(std::vector<Ray>{{{0, 0, 0}, {1, 0, 0}}}, hits);
  EXPECT_FALSE(hits[0].hit());
}

TEST_F(VisibilityTest, DegenerateTrianglesDoNotBreakIt) {
  Scene s = WithMaterial();
  AddRect(s, 2, 0.f, {-1, -1}, {1, 1});
  uint32_t a = s.AddVertex({-1, 0, 1}), b = s.AddVertex({0, 0, 1}), c = s.AddVertex({1, 0, 1});
  s.AddTriangle(a, b, c, 0);  // collinear: zero area
  s.AddTriangle(b, b, b, 0);  // a point
  s.AddQuad(a, b, b, a, 0);   // a collapsed quad
  auto v = Build(s);
  ASSERT_TRUE(v);
  auto visible = Test(*v, {{{0.5f, 0.5f, 2}, {-0.5f, -0.5f, 0.5f}},  // through the segment a-c
                           {{0, 1, 1}, {0, -1, 1}},                  // along it, through b
                           {{0, 0, 2}, {0, 0, -1}}});                // through the real quad
  EXPECT_EQ(visible, (std::vector<uint8_t>{1, 1, 0}));
}

TEST_F(VisibilityTest, SharedAndCopiedPositionsGiveTheSameAnswers) {
  Scene s = WithMaterial();
  AddRect(s, 2, 0.f, {-1, -1}, {1, 1});
  AddRect(s, 0, 0.5f, {-1, -1}, {1, 1});
  Scene copy = s;
  s.positions.reserve(s.positions.size() + 1);
  copy.positions.shrink_to_fit();
  ASSERT_EQ(copy.positions.capacity(), copy.positions.size());
  auto shared = Build(s), copied = Build(copy);
  ASSERT_TRUE(shared && copied);
  EXPECT_TRUE(shared->shares_positions());
  EXPECT_FALSE(copied->shares_positions());
  EXPECT_GT(copied->bytes(), shared->bytes());
  Rng rng(2);
  std::vector<Segment> segments;
  for (int i = 0; i < 1000; ++i) {
    segments.push_back({{rng.Range(-2, 2), rng.Range(-2, 2), rng.Range(-2, 2)},
                        {rng.Range(-2, 2), rng.Range(-2, 2), rng.Range(-2, 2)}});
  }
  EXPECT_EQ(Test(*shared, segments), Test(*copied, segments));
}

// A loaded scene's positions have no spare capacity (shrink_to_fit): the
// polygons from the first that uses the last vertex on are copied apart
// (geometry 1) and the rest share the positions. Same answers and the same
// polygon ids as fully shared positions, tail polygons included; fewer bytes
// than copying all positions.
TEST_F(VisibilityTest, ExactlySizedPositionsAreSharedWithACopiedTail) {
  Scene s = WithMaterial();
  for (int i = 0; i < 64; ++i) AddRect(s, 2, 0.1f * static_cast<float>(i), {0, 0}, {1, 1});
  for (int i = 0; i < 8; ++i) {  // the tail: triangles, the last using the last vertex
    uint32_t a = s.AddVertex({2, 0, 0.3f * static_cast<float>(i)}), b = s.AddVertex({3, 0, 0.3f * static_cast<float>(i)});
    uint32_t c = s.AddVertex({2, 1, 0.3f * static_cast<float>(i)});
    s.AddTriangle(a, b, c, 0);
  }
  Scene exact = s, spare = s;
  exact.positions.shrink_to_fit();
  ASSERT_EQ(exact.positions.capacity(), exact.positions.size());
  spare.positions.reserve(spare.positions.size() + 1);
  auto a = Build(exact), b = Build(spare);
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(a->shares_positions());
  EXPECT_TRUE(b->shares_positions());
  // All positions copied: the last vertex used by polygon 0.
  Scene early = exact;
  std::swap(early.positions.front(), early.positions.back());
  const auto last = static_cast<uint32_t>(early.positions.size() - 1);
  for (auto& poly : early.polygons)
    for (uint32_t& v : poly) v = v == 0 ? last : v == last ? 0 : v;
  early.positions.shrink_to_fit();
  auto c = Build(early);
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->shares_positions());
  EXPECT_LT(a->bytes(), c->bytes());

  Rng rng(9);
  std::vector<Segment> segments;
  std::vector<Ray> rays;
  for (int i = 0; i < 4000; ++i) {
    vec3 p(rng.Range(-0.5f, 3.5f), rng.Range(-0.5f, 1.5f), rng.Range(-1, 8));
    vec3 q(rng.Range(-0.5f, 3.5f), rng.Range(-0.5f, 1.5f), rng.Range(-1, 8));
    segments.push_back({p, q});
    rays.push_back({p, q - p});
  }
  EXPECT_EQ(Test(*a, segments), Test(*b, segments));
  EXPECT_EQ(Test(*a, segments), Test(*c, segments));
  std::vector<Hit> ha(rays.size()), hb(rays.size());
  a->Intersect(rays, ha);
  b->Intersect(rays, hb);
  size_t tail_hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    EXPECT_EQ(ha[i].polygon, hb[i].polygon) << i;
    EXPECT_EQ(ha[i].t, hb[i].t) << i;
    tail_hits += ha[i].hit() && ha[i].polygon >= 64;
  }
  EXPECT_GT(tail_hits, 10u);
}

// A planar convex quad (no parallelogram, off the axes) against its two
// triangles, split along either diagonal (hrad samples quads as v0 v1 v2 +
// v0 v2 v3; Embree splits its quad primitive as v0 v1 v3 + v2 v3 v1): rays
// through points inside, on both diagonals and outside are blocked alike.
TEST_F(VisibilityTest, QuadAndItsTwoTrianglesOccludeTheSameRays) {
  const glm::quat rotation = glm::angleAxis(0.9f, glm::normalize(vec3(2, -1, 3)));
  const vec3 shift(0.4f, -1.3f, 2.2f);
  const vec3 corners[4] = {{0, 0, 0}, {2.3f, 0.2f, 0}, {1.9f, 1.7f, 0}, {0.3f, 1.1f, 0}};
  auto make = [&](int split) {
    Scene s = WithMaterial();
    uint32_t v[4];
    for (int i = 0; i < 4; ++i) v[i] = s.AddVertex(rotation * corners[i] + shift);
    if (split == 0) s.AddQuad(v[0], v[1], v[2], v[3], 0);
    if (split == 1) s.AddTriangle(v[0], v[1], v[2], 0), s.AddTriangle(v[0], v[2], v[3], 0);
    if (split == 2) s.AddTriangle(v[0], v[1], v[3], 0), s.AddTriangle(v[2], v[3], v[1], 0);
    return s;
  };
  Scene quad = make(0), pair02 = make(1), pair13 = make(2);
  auto vq = Build(quad), v02 = Build(pair02), v13 = Build(pair13);
  ASSERT_TRUE(vq && v02 && v13);
  Rng rng(21);
  std::vector<Segment> inside, outside;
  const vec3 normal = rotation * vec3(0, 0, 1);
  const vec3 centre = 0.25f * (corners[0] + corners[1] + corners[2] + corners[3]);
  for (int i = 0; i < 6000; ++i) {
    vec3 target;
    const float t = rng.Range(0.01f, 0.99f);
    if (i % 3 == 0) {  // on a diagonal
      target = i % 2 ? glm::mix(corners[0], corners[2], t) : glm::mix(corners[1], corners[3], t);
    } else {  // inside one of the triangles v0 v1 v2, v0 v2 v3
      float a = rng.Uniform(), b = rng.Uniform();
      if (a + b > 1.f) a = 1.f - a, b = 1.f - b;
      const vec3 far = i % 2 ? corners[1] : corners[3];
      target = corners[0] + a * (far - corners[0]) + b * (corners[2] - corners[0]);
      target = glm::mix(centre, target, 0.98f);  // keep off the outer edges
    }
    const vec3 world = rotation * target + shift;
    const vec3 from = world + normal * rng.Range(0.2f, 3.f) +
                      rotation * vec3(rng.Range(-2, 2), rng.Range(-2, 2), 0);
    inside.push_back({from, from + 2.f * (world - from)});
    // Outside: beyond an edge's midpoint, away from the quad's centre.
    const vec3 mid = 0.5f * (corners[i % 4] + corners[(i + 1) % 4]);
    const vec3 off = rotation * (mid + rng.Range(0.05f, 0.5f) * (mid - centre)) + shift;
    outside.push_back({off + normal, off - normal});
  }
  const auto q_in = Test(*vq, inside), q_out = Test(*vq, outside);
  EXPECT_EQ(Count(q_in, 1), 0u);
  EXPECT_EQ(Count(q_out, 0), 0u);
  EXPECT_EQ(Test(*v02, inside), q_in);
  EXPECT_EQ(Test(*v13, inside), q_in);
  EXPECT_EQ(Test(*v02, outside), q_out);
  EXPECT_EQ(Test(*v13, outside), q_out);
}

TEST_F(VisibilityTest, ReportsBuildProgress) {
  Scene s = WithMaterial();
  for (int i = 0; i < 1000; ++i) AddRect(s, 2, static_cast<float>(i), {0, 0}, {1, 1});
  Progress progress("bvh", Visibility::kBuildProgressSteps, /*enabled=*/false);
  VisibilityOptions options;
  options.progress = &progress;
  EXPECT_TRUE(Build(s, options));
}

TEST_F(VisibilityTest, RejectsBadInput) {
  Scene s = WithMaterial();
  AddRect(s, 2, 0.f, {-1, -1}, {1, 1});
  Scene nan = s;
  nan.positions[1].y = std::numeric_limits<float>::quiet_NaN();
  auto v = Visibility::Build(nan);
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(v.status().code(), StatusCode::kInvalidInput);
  Scene out_of_range = s;
  out_of_range.polygons[0][2] = 99;
  v = Visibility::Build(out_of_range);
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(v.status().code(), StatusCode::kInvalidInput);
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// VisibilityOptions::hits_by_side: of a quad and its back-to-back twin
// (a two-sided surface), a front ray meets the one whose front faces it
// and a back ray the one whose back does, from either side and whichever
// of the two comes first in the scene; a lone quad is hit only on the side
// asked for. Without it the closest hit of the coincident pair is either.
TEST_F(VisibilityTest, HitsBySideSkipABackToBackTwin) {
  using Side = Ray::Side;
  for (bool twin_first : {false, true}) {
    Scene s = WithMaterial();
    AddRect(s, 2, 0.f, {-1, -1}, {1, 1});  // faces +z (x, y counter-clockwise seen from +z)
    const PolygonIndices q = s.polygons[0];
    s.AddQuad(q[3], q[2], q[1], q[0], 0);  // the twin, facing -z
    if (twin_first) std::swap(s.polygons[0], s.polygons[1]);
    const uint32_t up = twin_first ? 1u : 0u, down = 1u - up;
    const std::array<glm::vec3, 4> c = s.Corners(up);
    ASSERT_GT(geometry::Normal(std::span<const glm::vec3>(c.data(), 4)).z, 0.f);
    VisibilityOptions options;
    options.hits_by_side = true;
    auto v = Build(s, options);
    ASSERT_TRUE(v);
    const glm::vec3 above{0.2f, 0.3f, 1}, below{0.2f, 0.3f, -1}, downward{0, 0, -1}, upward{0, 0, 1};
    std::vector<Ray> rays = {{above, downward, INFINITY, Side::kFront}, {below, upward, INFINITY, Side::kFront},
                             {above, downward, INFINITY, Side::kBack}, {below, upward, INFINITY, Side::kBack}};
    std::vector<Hit> hits(rays.size());
    v->Intersect(rays, hits);
    EXPECT_EQ(hits[0].polygon, up) << twin_first;
    EXPECT_FLOAT_EQ(hits[0].t, 1.f);
    EXPECT_EQ(hits[1].polygon, down) << twin_first;
    EXPECT_EQ(hits[2].polygon, down) << twin_first;
    EXPECT_EQ(hits[3].polygon, up) << twin_first;
  }
  Scene lone = WithMaterial();
  AddRect(lone, 2, 0.f, {-1, -1}, {1, 1});
  VisibilityOptions options;
  options.hits_by_side = true;
  auto v = Build(lone, options);
  ASSERT_TRUE(v);
  std::vector<Hit> hits(3);
  v->Intersect(std::vector<Ray>{{{0, 0, 1}, {0, 0, -1}, INFINITY, Side::kFront},
                                {{0, 0, -1}, {0, 0, 1}, INFINITY, Side::kFront},
                                {{0, 0, -1}, {0, 0, 1}, INFINITY, Side::kAny}},
               hits);
  EXPECT_TRUE(hits[0].hit());
  EXPECT_FALSE(hits[1].hit());  // its back
  EXPECT_TRUE(hits[2].hit());
}

}  // namespace
}  // namespace hrad
