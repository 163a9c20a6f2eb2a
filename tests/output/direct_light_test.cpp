// DirectLight: the emitters' light at points, and which emitters a
// receiver gathers from; and the lit scene writer's use of it.
#include "output/direct_light.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <span>
#include <utility>
#include <functional>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <glm/common.hpp>

#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "hrad/scene_io.h"
#include "fake_solution.h"
#include "output/lit_scene_writer.h"
#include "render/lit_shader.h"

namespace hrad {
namespace {

constexpr float kExitance = 10.f;

// A 4 x 4 m floor (y = 0, facing up) centred on the origin, and a 1 x 1 m
// light facing down at height 1 above its centre.
struct Room {
  Scene scene;
  uint32_t floor = 0, light = 0;
  uint32_t white = 0, lamp = 0;
};

Room MakeRoom() {
  Room r;
  Scene& s = r.scene;
  r.white = s.AddMaterial({"white", glm::vec3(0.5f), glm::vec3(0.f)});
  r.lamp = s.AddMaterial({"lamp", glm::vec3(0.f), glm::vec3(kExitance)});
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, uint32_t m) {
    const uint32_t i = s.AddVertex(a), j = s.AddVertex(b), k = s.AddVertex(c), l = s.AddVertex(d);
    s.AddQuad(i, j, k, l, m);
    return static_cast<uint32_t>(s.polygon_count() - 1);
  };
  r.floor = quad({-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}, r.white);                       // normal +y
  r.light = quad({-0.5f, 1, -0.5f}, {0.5f, 1, -0.5f}, {0.5f, 1, 0.5f}, {-0.5f, 1, 0.5f}, r.lamp);  // normal -y
  return r;
}

// An opaque grey quad at height 0.5 over x in [-3, 0]: it hides the half
// x < 0 of the light from the floor's centre line.
void AddBlocker(Room& r) {
  Scene& s = r.scene;
  const uint32_t grey = s.AddMaterial({"grey", glm::vec3(0.3f), glm::vec3(0.f)});
  const uint32_t a = s.AddVertex({-3, 0.5f, -3}), b = s.AddVertex({-3, 0.5f, 3}), c = s.AddVertex({0, 0.5f, 3}),
                 d = s.AddVertex({0, 0.5f, -3});
  s.AddQuad(a, b, c, d, grey);
}

std::unique_ptr<Visibility> Build(const Scene& s) {
  auto v = Visibility::Build(s);
  EXPECT_TRUE(v.ok()) << v.status().message();
  return std::move(*v);
}

// Point form factor to a parallel rectangle of half-sides a, b centred
// above, at height h (four corner terms of the classical formula).
double CentredRectangleFormFactor(double a, double b, double h) {
  const double x = a / h, y = b / h;
  const double corner = (x / std::sqrt(1 + x * x) * std::atan(y / std::sqrt(1 + x * x)) +
                         y / std::sqrt(1 + y * y) * std::atan(x / std::sqrt(1 + y * y))) /
                        (2.0 * std::numbers::pi);
  return 4.0 * corner;
}

glm::vec3 GatherOne(const DirectLight& d, const Room& r, glm::vec3 point) {
  std::vector<uint32_t> emitters;
  d.Select(r.floor, 1.f, emitters);
  glm::vec3 out(-1.f);
  d.Gather(r.floor, emitters, std::span<const glm::vec3>(&point, 1), std::span<glm::vec3>(&out, 1));
  return out;
}

TEST(DirectLightTest, UnderALightItIsTheExactFormFactorTimesTheExitance) {
  const Room r = MakeRoom();
  auto vis = Build(r.scene);
  DirectLight d(r.scene, *vis);
  ASSERT_EQ(d.emitter_count(), 1u);
  const double expected = static_cast<double>(kExitance) * CentredRectangleFormFactor(0.5, 0.5, 1.0);  // 2.3945
  const glm::vec3 h = GatherOne(d, r, {0, 0, 0});
  EXPECT_NEAR(h.x, expected, 1e-4 * expected);
  EXPECT_EQ(h.x, h.y);
  EXPECT_EQ(h.x, h.z);
  // Off the axis the light is seen obliquely: less.
  EXPECT_LT(GatherOne(d, r, {1.5f, 0, 0}).x, 0.5f * h.x);
  // The light does not light itself.
  std::vector<uint32_t> own;
  d.Select(r.light, 1.f, own);
  EXPECT_TRUE(own.empty());
}

TEST(DirectLightTest, ABlockerCastsItsShadowAndHalvesTheLightUnderItsEdge) {
  Room open = MakeRoom();
  Room blocked = MakeRoom();
  AddBlocker(blocked);
  auto vis_open = Build(open.scene), vis_blocked = Build(blocked.scene);
  DirectLightOptions o;
  o.rays = 64;  // 8 x 8 strata: the blocker's edge runs between two columns of them
  DirectLight lit(open.scene, *vis_open, o), shaded(blocked.scene, *vis_blocked, o);
  const glm::vec3 centre = GatherOne(lit, open, {0, 0, 0});
  ASSERT_GT(centre.x, 1.f);
  // Under the blocker's edge the half x < 0 of the light is hidden; by
  // symmetry that is half the form factor.
  EXPECT_NEAR(GatherOne(shaded, blocked, {0, 0, 0}).x, 0.5f * centre.x, 1e-3f * centre.x);
  // Deep in its shadow nothing arrives, in the open all of it.
  EXPECT_EQ(GatherOne(shaded, blocked, {-1.5f, 0, 0}).x, 0.f);
  EXPECT_EQ(GatherOne(shaded, blocked, {1.5f, 0, 0}).x, GatherOne(lit, open, {1.5f, 0, 0}).x);
  EXPECT_GT(shaded.rays(), 0u);
}

// With clusters over the scene, an emitter whose shaft to the receiving
// polygon is proven empty gets no ray and the light its rays would give,
// bit for bit; a blocker in the shaft leaves it to the rays.
TEST(DirectLightTest, AProvenShaftCastsNoRaysAndGivesTheSameLight) {
  const Room open = MakeRoom();
  Room blocked = MakeRoom();
  AddBlocker(blocked);
  auto vis_open = Build(open.scene), vis_blocked = Build(blocked.scene);
  const Hierarchy clusters_open(open.scene), clusters_blocked(blocked.scene);
  DirectLightOptions cast, proven;
  cast.rays = proven.rays = 6;  // not a power of two: f x 6 / 6 is not always f
  proven.occluders = &clusters_open;
  DirectLight with_rays(open.scene, *vis_open, cast), with_proof(open.scene, *vis_open, proven);
  std::vector<uint32_t> emitters;
  with_proof.Select(open.floor, 1.f, emitters);
  ASSERT_EQ(emitters.size(), 1u);
  const uint32_t clear = with_proof.ClearMask(open.floor, emitters);
  EXPECT_EQ(clear, 1u);
  EXPECT_EQ(with_rays.ClearMask(open.floor, emitters), 0u);  // no clusters: nothing proven
  for (glm::vec3 x : {glm::vec3(0.f), glm::vec3(1.5f, 0.f, -0.7f), glm::vec3(-1.9f, 0.f, 1.3f)}) {
    glm::vec3 a(-1.f), b(-1.f);
    with_rays.Gather(open.floor, emitters, {&x, 1}, {&a, 1});
    with_proof.Gather(open.floor, emitters, {&x, 1}, {&b, 1}, clear);
    EXPECT_EQ(a, b) << x.x << " " << x.z;
    EXPECT_GT(a.x, 0.f);
  }
  EXPECT_GT(with_rays.rays(), 0u);
  EXPECT_EQ(with_proof.rays(), 0u);
  proven.occluders = &clusters_blocked;
  DirectLight shaded(blocked.scene, *vis_blocked, proven);
  std::vector<uint32_t> blocked_emitters;
  shaded.Select(blocked.floor, 1.f, blocked_emitters);
  ASSERT_EQ(blocked_emitters.size(), 1u);
  EXPECT_EQ(shaded.ClearMask(blocked.floor, blocked_emitters), 0u);
}

TEST(DirectLightTest, SelectsTheStrongestEmittersThatCanReachTheReceiver) {
  Room r = MakeRoom();
  Scene& s = r.scene;
  auto quad_at = [&](float y, float half, bool facing_down, glm::vec3 emission) {
    const uint32_t m = s.AddMaterial({"l", glm::vec3(0.f), emission});
    const uint32_t a = s.AddVertex({-half, y, -half}), b = s.AddVertex({half, y, -half}),
                   c = s.AddVertex({half, y, half}), d = s.AddVertex({-half, y, half});
    if (facing_down) {
      s.AddQuad(a, b, c, d, m);
    } else {
      s.AddQuad(d, c, b, a, m);
    }
    return static_cast<uint32_t>(s.polygon_count() - 1);
  };
  quad_at(6.f, 0.5f, true, glm::vec3(kExitance));  // seen past the first one's edge from (2, 0, 0)
  quad_at(40.f, 0.5f, true, glm::vec3(kExitance));  // far: its bound is under a hundredth
  quad_at(1.5f, 0.5f, false, glm::vec3(100.f));     // faces away from the floor
  quad_at(-1.f, 0.5f, true, glm::vec3(100.f));      // behind the floor
  auto vis = Build(s);
  DirectLightOptions o;
  o.max_emitters = 8;
  DirectLight d(s, *vis, o);
  ASSERT_EQ(d.emitter_count(), 5u);
  // The floor's scale: the irradiance of the nearest light at its centre.
  std::vector<uint32_t> chosen;
  d.Select(r.floor, 2.4f, chosen);
  ASSERT_EQ(chosen.size(), 2u);  // the light at 1 m and the one at 6 m, strongest first
  // Gathered one at a time at the floor's centre: the first is the near
  // light, and it hides the second.
  glm::vec3 centre(0.f), h1(0.f), h2(0.f);
  d.Gather(r.floor, std::span<const uint32_t>(&chosen[0], 1), std::span<const glm::vec3>(&centre, 1),
           std::span<glm::vec3>(&h1, 1));
  d.Gather(r.floor, std::span<const uint32_t>(&chosen[1], 1), std::span<const glm::vec3>(&centre, 1),
           std::span<glm::vec3>(&h2, 1));
  EXPECT_NEAR(h1.x, static_cast<double>(kExitance) * CentredRectangleFormFactor(0.5, 0.5, 1.0), 1e-3);
  EXPECT_EQ(h2.x, 0.f);
  const glm::vec3 corner(2.f, 0.f, 2.f);
  d.Gather(r.floor, std::span<const uint32_t>(&chosen[1], 1), std::span<const glm::vec3>(&corner, 1),
           std::span<glm::vec3>(&h2, 1));
  EXPECT_GT(h2.x, 0.f);
  EXPECT_LT(h2.x, 0.1f * h1.x);
  // At most one: the strongest.
  o.max_emitters = 1;
  DirectLight one(s, *vis, o);
  one.Select(r.floor, 2.4f, chosen);
  ASSERT_EQ(chosen.size(), 1u);
  d.Gather(r.floor, std::span<const uint32_t>(&chosen[0], 1), std::span<const glm::vec3>(&centre, 1),
           std::span<glm::vec3>(&h2, 1));
  EXPECT_EQ(h2.x, h1.x);
  // A receiver so bright that no light reaches a hundredth of it selects none.
  d.Select(r.floor, 1e6f, chosen);
  EXPECT_TRUE(chosen.empty());
}

constexpr int kLeaves = 8;  // a side of the floor's leaves, 0.5 m each

// The blocked room's floor as 8 x 8 leaves holding the exact mean of
// reflectance x direct light: what a perfect constant-element solve of the
// direct light gives.
std::vector<LeafPatch> LeafMeans(const Room& r, const DirectLight& exact) {
  constexpr int kSamples = 16;
  std::vector<uint32_t> emitters;
  exact.Select(r.floor, 0.f, emitters);
  std::vector<LeafPatch> leaves;
  for (int j = 0; j < kLeaves; ++j)
    for (int i = 0; i < kLeaves; ++i) {
      const float s = 1.f / kLeaves, u = static_cast<float>(i) * s, v = static_cast<float>(j) * s;
      // The floor: P(u, v) = (-2, 0, -2) + u (0, 0, 4) + v (4, 0, 0).
      auto at = [](float uu, float vv) { return glm::vec3(-2.f + 4.f * vv, 0.f, -2.f + 4.f * uu); };
      LeafPatch p{};
      p.polygon = r.floor;
      p.params = {{u, v}, {u + s, v}, {u + s, v + s}, {u, v + s}};
      for (const glm::vec2& q : p.params) p.corners.push_back(at(q.x, q.y));
      std::vector<glm::vec3> points, h(kSamples * kSamples);
      for (int b = 0; b < kSamples; ++b)
        for (int a = 0; a < kSamples; ++a)
          points.push_back(at(u + s * (static_cast<float>(a) + 0.5f) / kSamples,
                              v + s * (static_cast<float>(b) + 0.5f) / kSamples));
      exact.Gather(r.floor, emitters, points, h);
      glm::vec3 mean(0.f);
      for (const glm::vec3& x : h) mean += x / static_cast<float>(h.size());
      p.irradiance = mean;
      p.radiosity = 0.5f * mean;
      p.area = 1.f;
      leaves.push_back(p);
    }
  return leaves;
}

// The radiosity a lit scene shows at floor points (y = 0), interpolated
// across its polygons as hrad compare and render do; `polygons`: how many
// floor polygons it has.
std::vector<float> FloorRadiosity(const std::string& path, std::span<const glm::vec3> points, size_t* polygons) {
  std::vector<glm::vec3> radiosity;
  LoadOptions o;
  o.vertex_radiosity = &radiosity;
  auto lit = LoadScene(path, o);
  EXPECT_TRUE(lit.ok()) << lit.status().message();
  std::vector<float> out;
  for (const glm::vec3& x : points) {
    float b = -1.f;
    for (uint32_t q = 0; q < lit->polygon_count() && b < 0.f; ++q) {
      const std::array<glm::vec3, 4> c = lit->Corners(q);
      if (c[0].y != 0.f) continue;
      // Inside one of its triangles (0 1 2), (0 2 3), seen from above?
      auto inside = [&](glm::vec3 a, glm::vec3 bb, glm::vec3 cc) {
        auto edge = [&](glm::vec3 p0, glm::vec3 p1) {
          return (p1.x - p0.x) * (x.z - p0.z) - (p1.z - p0.z) * (x.x - p0.x);
        };
        const float e0 = edge(a, bb), e1 = edge(bb, cc), e2 = edge(cc, a);
        return (e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0);
      };
      if (inside(c[0], c[1], c[2]) || (lit->IsQuad(q) && inside(c[0], c[2], c[3])))
        b = InterpolateVertexRadiosity(*lit, radiosity, q, x).x;
    }
    EXPECT_GE(b, 0.f) << "no floor polygon at " << x.x << " " << x.z;
    out.push_back(b);
  }
  *polygons = 0;
  for (uint32_t q = 0; q < lit->polygon_count(); ++q) *polygons += lit->Corners(q)[0].y == 0.f;
  return out;
}

TEST(DirectLightTest, TheLitSceneFollowsTheDirectLightWhereItsLeavesOnlyAveragedIt) {
  Room r = MakeRoom();
  AddBlocker(r);
  auto vis = Build(r.scene);
  DirectLightOptions exact_options;
  exact_options.rays = 256;
  const DirectLight exact(r.scene, *vis, exact_options);
  const FakeSolution solution(LeafMeans(r, exact));
  const DirectLight direct(r.scene, *vis);  // the defaults
  const std::string dir = (std::filesystem::temp_directory_path() / ("hrad_direct_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(WriteLitScene(r.scene, solution, dir + "/mean.glb").ok());
  ASSERT_TRUE(WriteLitScene(r.scene, solution, dir + "/direct.glb", 65536, &direct).ok());
  // Scored at 32 x 32 points across the floor against the exact radiosity
  // there (0.5 x the direct light).
  std::vector<glm::vec3> points;
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i)
      points.push_back({-2.f + 4.f * (static_cast<float>(i) + 0.5f) / 32.f, 0.f,
                        -2.f + 4.f * (static_cast<float>(j) + 0.5f) / 32.f});
  size_t mean_polygons = 0, direct_polygons = 0;
  const std::vector<float> mean = FloorRadiosity(dir + "/mean.glb", points, &mean_polygons);
  const std::vector<float> gathered = FloorRadiosity(dir + "/direct.glb", points, &direct_polygons);
  std::filesystem::remove_all(dir);
  std::vector<uint32_t> emitters;
  exact.Select(r.floor, 0.f, emitters);
  std::vector<glm::vec3> h(points.size());
  exact.Gather(r.floor, emitters, points, h);
  double mean_error = 0.0, gathered_error = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const double truth = 0.5 * static_cast<double>(h[i].x);
    mean_error += std::abs(static_cast<double>(mean[i]) - truth);
    gathered_error += std::abs(static_cast<double>(gathered[i]) - truth);
  }
  mean_error /= static_cast<double>(points.size());
  gathered_error /= static_cast<double>(points.size());
  // The leaves' means blur the light's falloff and the blocker's shadow;
  // the vertices' own light, and the leaves split where it bends, follow them.
  EXPECT_EQ(mean_polygons, static_cast<size_t>(kLeaves * kLeaves));
  EXPECT_GT(direct_polygons, mean_polygons);
  EXPECT_GT(mean_error, 0.02);
  EXPECT_LT(gathered_error, 0.35 * mean_error) << mean_error;  // measured 0.29 x
}

// A shelf's lowest board 5 cm over a corner of the floor: the far light
// that the floor's leaves received (4 W/m^2 each, beside the lamp's) does
// not reach the floor under it (output/local_openness.h; the writer's
// FarShadows). Open points keep their leaves' light; a solution without a
// near field, whose far light holds what near surfaces reflect, is left
// as it was.
// The room with a board 5 cm over the floor's corner x in [1, 2], z in
// [-2, -1] (facing down), a ceiling 4 m up facing down (the far surface
// whose light the board hides, beyond the reach of the floor's 0.5 m
// leaves, 4 diameters) and walls all round facing in (a ray that nothing
// meets nearby meets a lit surface, as in a room: FarView takes such rays
// to bring 1).
Room ShelfRoom() {
  Room r = MakeRoom();
  const uint32_t board = r.scene.AddMaterial({"board", glm::vec3(0.5f), glm::vec3(0.f)});
  Scene& s = r.scene;
  const std::array<std::array<glm::vec3, 4>, 6> quads = {{
      {{{1, 0.05f, -2}, {2, 0.05f, -2}, {2, 0.05f, -1}, {1, 0.05f, -1}}},
      {{{-6, 4, -6}, {6, 4, -6}, {6, 4, 6}, {-6, 4, 6}}},
      {{{6, 0, -6}, {6, 0, 6}, {6, 4, 6}, {6, 4, -6}}},
      {{{-6, 0, -6}, {-6, 4, -6}, {-6, 4, 6}, {-6, 0, 6}}},
      {{{-6, 0, 6}, {-6, 4, 6}, {6, 4, 6}, {6, 0, 6}}},
      {{{-6, 0, -6}, {6, 0, -6}, {6, 4, -6}, {-6, 4, -6}}},
  }};
  for (const auto& q : quads) s.AddQuad(s.AddVertex(q[0]), s.AddVertex(q[1]), s.AddVertex(q[2]), s.AddVertex(q[3]), board);
  return r;
}

// LeafMeans of the direct light gathered with 256 rays a point.
std::vector<LeafPatch> ExactLeafMeans(const Room& r, const Visibility& vis) {
  DirectLightOptions exact_options;
  exact_options.rays = 256;
  const DirectLight exact(r.scene, vis, exact_options);
  return LeafMeans(r, exact);
}

// The floor's radiosity at `points` in the lit scene of each (solution,
// direct light), written to a temporary folder.
std::vector<std::vector<float>> FloorRadiosityOf(const Scene& scene,
                                                 std::span<const std::pair<const Solution*, const DirectLight*>> runs,
                                                 std::span<const glm::vec3> points) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("hrad_floor_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  std::vector<std::vector<float>> out;
  size_t n = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    const std::string path = dir + "/" + std::to_string(i) + ".glb";
    EXPECT_TRUE(WriteLitScene(scene, *runs[i].first, path, 65536, runs[i].second).ok());
    out.push_back(FloorRadiosity(path, points, &n));
  }
  std::filesystem::remove_all(dir);
  return out;
}

TEST(DirectLightTest, ABoardOverTheFloorShadowsItsFarLight) {
  Room r = ShelfRoom();
  auto vis = Build(r.scene);
  std::vector<LeafPatch> leaves = ExactLeafMeans(r, *vis);
  constexpr float kFar = 4.f;
  for (LeafPatch& l : leaves) l.irradiance += kFar, l.radiosity += 0.5f * kFar;
  // Every surface reflects 1 W/m^2 (FarView's weights).
  const FakeSolution with_near_field(leaves, true, glm::vec3(1.f)), without(leaves, false, glm::vec3(1.f));
  const DirectLight direct(r.scene, *vis);  // the defaults: far shadows on
  DirectLightOptions off_options;
  off_options.far_shadows = false;
  const DirectLight direct_off(r.scene, *vis, off_options);
  // Under the board's middle, at its edge's middle, and in the open.
  const std::vector<glm::vec3> points = {{1.5f, 0.f, -1.5f}, {1.f, 0.f, -1.5f}, {-1.5f, 0.f, 1.5f}};
  const std::vector<std::pair<const Solution*, const DirectLight*>> runs = {
      {&with_near_field, &direct}, {&with_near_field, &direct_off}, {&without, &direct}};
  const std::vector<std::vector<float>> floor = FloorRadiosityOf(r.scene, runs, points);
  const std::vector<float>&on = floor[0], &off = floor[1], &none = floor[2];
  ASSERT_EQ(on.size(), 3u);
  EXPECT_GT(off[0], 0.5f * kFar * 0.95f);  // the leaves' far light, the lamp hidden
  EXPECT_LT(on[0], 0.1f * off[0]);         // under the board: its far light gone
  EXPECT_LT(on[1], 0.9f * off[1]);         // under its edge: part of it
  EXPECT_GT(on[1], on[0]);
  EXPECT_NEAR(on[2], off[2], 1e-4f * off[2]);  // in the open: as it was
  for (size_t i = 0; i < points.size(); ++i) EXPECT_EQ(none[i], off[i]) << i;
}

TEST(DirectLightTest, AFarShareIsSpreadOverTheRegionThatGatheredIt) {
  // ShelfRoom. The floor's far light gathered
  // (a) over the polygon, (b) by each leaf's own links (each leaf its
  // region), (c) by links at one element above all the leaves (one region,
  // as (a)). A vertex on the board's edge is half open: over its polygon's
  // mean openness it keeps half; over each of its leaves', the leaf under
  // the board (corners half open and closed) gives it all of its light.
  Room r = ShelfRoom();
  auto vis = Build(r.scene);
  const std::vector<LeafPatch> base = ExactLeafMeans(r, *vis);
  auto with = [&](bool own, bool one_region) {
    std::vector<LeafPatch> leaves = base;
    for (size_t i = 0; i < leaves.size(); ++i) {
      leaves[i].irradiance += 4.f, leaves[i].radiosity += 2.f;
      leaves[i].gathered = own ? std::vector<float>{0.f, 0.f, 0.f, 1.f} : std::vector<float>{1.f};
      leaves[i].path = one_region ? 0 : i;  // 8 x 8 leaves, 3 levels deep
    }
    return leaves;
  };
  const DirectLight direct(r.scene, *vis);
  const FakeSolution polygon(with(false, false), true, glm::vec3(1.f)), leaf(with(true, false), true, glm::vec3(1.f)),
      element(with(true, true), true, glm::vec3(1.f));
  const std::vector<glm::vec3> points = {{1.f, 0.f, -1.5f}, {1.5f, 0.f, -1.5f}};
  const std::vector<std::pair<const Solution*, const DirectLight*>> runs = {
      {&polygon, &direct}, {&leaf, &direct}, {&element, &direct}};
  const std::vector<std::vector<float>> floor = FloorRadiosityOf(r.scene, runs, points);
  const std::vector<float>&a = floor[0], &b = floor[1], &c = floor[2];
  ASSERT_EQ(a.size(), 2u);
  EXPECT_GT(b[0], a[0] + 0.25f * 0.5f * 4.f);  // the edge: a quarter of its far light more at least
  EXPECT_EQ(c[0], a[0]);                       // one region is one region, at whatever depth
  EXPECT_EQ(c[1], a[1]);
  // Under the board's middle, darker than at its edge, and over the
  // polygon (a) all but dark.
  EXPECT_LT(b[1], 0.5f * b[0]);
  EXPECT_LT(a[1], 0.2f * a[0]);
}

}  // namespace
}  // namespace hrad
