// DirectLight: the emitters' light at points, and which emitters a
// receiver gathers from; and the lit scene writer's use of it.
#include "output/direct_light.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "hrad/solver.h"
#include "output/lit_scene_writer.h"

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
  const double expected = double{kExitance} * CentredRectangleFormFactor(0.5, 0.5, 1.0);  // 2.3945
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
  EXPECT_NEAR(h1.x, double{kExitance} * CentredRectangleFormFactor(0.5, 0.5, 1.0), 1e-3);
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

// A solution of the blocked room whose floor leaves (8 x 8) hold the exact
// mean of reflectance x direct light: what a perfect constant-element solve
// of the direct light gives.
class LeafMeans final : public Solution {
 public:
  LeafMeans(const Room& r, const DirectLight& exact) {
    constexpr int kSamples = 16;
    std::vector<uint32_t> emitters;
    exact.Select(r.floor, 0.f, emitters);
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
        leaves_.push_back(p);
      }
  }
  glm::vec3 RadiosityAt(uint32_t, float, float) const override { return glm::vec3(0.f); }
  glm::vec3 RadiosityAtPoint(uint32_t, glm::vec3) const override { return glm::vec3(0.f); }
  void ForEachLeaf(const std::function<void(const LeafPatch&)>& visit) const override {
    for (const LeafPatch& l : leaves_) visit(l);
  }

 private:
  std::vector<LeafPatch> leaves_;
};

// The lit scene's floor vertices: position and _RADIOSITY.
std::vector<std::pair<glm::vec3, glm::vec3>> ReadVertices(const std::string& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model m;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, path)) << err;
  std::vector<std::pair<glm::vec3, glm::vec3>> out;
  for (const auto& mesh : m.meshes)
    for (const auto& prim : mesh.primitives) {
      auto read = [&](int accessor) {
        const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(accessor)];
        const tinygltf::BufferView& v = m.bufferViews[static_cast<size_t>(a.bufferView)];
        std::vector<glm::vec3> x(a.count);
        std::memcpy(x.data(), m.buffers[static_cast<size_t>(v.buffer)].data.data() + v.byteOffset + a.byteOffset,
                    a.count * sizeof(glm::vec3));
        return x;
      };
      const auto p = read(prim.attributes.at("POSITION")), b = read(prim.attributes.at("_RADIOSITY"));
      for (size_t i = 0; i < p.size(); ++i) out.push_back({p[i], b[i]});
    }
  return out;
}

TEST(DirectLightTest, TheLitSceneVerticesGetTheirOwnDirectLightInPlaceOfTheLeavesMean) {
  Room r = MakeRoom();
  AddBlocker(r);
  auto vis = Build(r.scene);
  DirectLightOptions exact_options;
  exact_options.rays = 256;
  const DirectLight exact(r.scene, *vis, exact_options);
  const LeafMeans solution(r, exact);
  const DirectLight direct(r.scene, *vis);  // the defaults
  const std::string dir = (std::filesystem::temp_directory_path() / ("hrad_direct_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(WriteLitScene(r.scene, solution, dir + "/mean.glb").ok());
  ASSERT_TRUE(WriteLitScene(r.scene, solution, dir + "/direct.glb", 65536, &direct).ok());
  const auto mean = ReadVertices(dir + "/mean.glb"), gathered = ReadVertices(dir + "/direct.glb");
  std::filesystem::remove_all(dir);
  ASSERT_EQ(mean.size(), gathered.size());
  // The floor's vertices by their place on its grid (x, z = -2, -1.5, ..., 2).
  std::map<std::pair<int, int>, std::pair<float, float>> at;  // mean, gathered
  for (size_t i = 0; i < mean.size(); ++i) {
    const glm::vec3 x = mean[i].first;
    if (x.y != 0.f) continue;
    ASSERT_EQ(x, gathered[i].first);
    at[{static_cast<int>(std::lround(2.f * x.x)), static_cast<int>(std::lround(2.f * x.z))}] = {
        mean[i].second.x, gathered[i].second.x};
  }
  ASSERT_EQ(at.size(), static_cast<size_t>((kLeaves + 1) * (kLeaves + 1)));
  // Scored as hrad compare and viewers read a lit scene, by interpolation:
  // at the middle of every leaf edge, the mean of its two ends, against the
  // exact radiosity there (0.5 x the direct light).
  std::vector<uint32_t> emitters;
  exact.Select(r.floor, 0.f, emitters);
  double mean_error = 0.0, gathered_error = 0.0;
  int edges = 0;
  for (int a = -4; a <= 4; ++a)
    for (int b = -4; b < 4; ++b)
      for (bool along_x : {false, true}) {
        const std::pair<int, int> p0 = along_x ? std::pair{b, a} : std::pair{a, b};
        const std::pair<int, int> p1 = along_x ? std::pair{b + 1, a} : std::pair{a, b + 1};
        const glm::vec3 mid(0.25f * static_cast<float>(p0.first + p1.first), 0.f,
                            0.25f * static_cast<float>(p0.second + p1.second));
        glm::vec3 h(0.f);
        exact.Gather(r.floor, emitters, std::span<const glm::vec3>(&mid, 1), std::span<glm::vec3>(&h, 1));
        const double truth = 0.5 * static_cast<double>(h.x);
        mean_error += std::abs(0.5 * static_cast<double>(at[p0].first + at[p1].first) - truth);
        gathered_error += std::abs(0.5 * static_cast<double>(at[p0].second + at[p1].second) - truth);
        ++edges;
      }
  ASSERT_EQ(edges, 2 * kLeaves * (kLeaves + 1));
  // The leaves' means blur the light's falloff and the blocker's shadow;
  // the vertices' own light follows them.
  EXPECT_GT(mean_error, 0.02 * edges);
  EXPECT_LT(gathered_error, 0.35 * mean_error) << mean_error;  // measured: 0.21 x
}

}  // namespace
}  // namespace hrad
