// WriteLitScene: leaves as polygons, per-vertex _RADIOSITY and COLOR_0, read
// back with tinygltf and with LoadScene.
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "hrad/scene_io.h"
#include "hrad/solver.h"
#include "fake_solution.h"
#include "output/lit_scene_writer.h"
#include "scene/procedural.h"

namespace hrad {
namespace {

namespace fs = std::filesystem;

class LitSceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("hrad_lit_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    return names;
  }
  fs::path dir_;
};

LeafPatch MakeLeaf(uint32_t polygon, std::vector<glm::vec3> corners, std::vector<glm::vec2> params, glm::vec3 b) {
  LeafPatch p{};
  p.polygon = polygon;
  p.corners = std::move(corners);
  p.params = std::move(params);
  p.radiosity = b;
  const glm::vec3 c0 = p.corners[0];
  float area = 0.5f * glm::length(glm::cross(p.corners[1] - c0, p.corners[2] - c0));
  if (p.corners.size() == 4) area += 0.5f * glm::length(glm::cross(p.corners[2] - c0, p.corners[3] - c0));
  p.area = area;
  return p;
}

// A unit quad in z = 0 (2x2 leaves) and a triangle beside it (one leaf
// corner subdivided: three small leaves and a flipped middle one).
struct TestCase {
  Scene scene;
  std::vector<LeafPatch> leaves;
};

TestCase MakeCase() {
  TestCase t;
  Scene& s = t.scene;
  Material white;
  white.name = "white";
  white.reflectance = glm::vec3(0.5f);
  Material light;
  light.name = "light";
  light.reflectance = glm::vec3(0.f);
  light.emission = glm::vec3(10.f);
  const uint32_t mw = s.AddMaterial(white);
  const uint32_t ml = s.AddMaterial(light);
  // Quad v0 (0,0,0) v1 (1,0,0) v2 (1,1,0) v3 (0,1,0): P(u, v) = v0 + u (v1 - v0) + v (v3 - v0).
  const uint32_t a = s.AddVertex({0, 0, 0}), b = s.AddVertex({1, 0, 0}), c = s.AddVertex({1, 1, 0}),
                 d = s.AddVertex({0, 1, 0});
  s.AddQuad(a, b, c, d, mw);
  // Triangle (2,0,0) (3,0,0) (2,1,0): P(u, v) = t0 + u (t1 - t0) + v (t2 - t0).
  const uint32_t e = s.AddVertex({2, 0, 0}), f = s.AddVertex({3, 0, 0}), g = s.AddVertex({2, 1, 0});
  s.AddTriangle(e, f, g, ml);
  Camera cam;
  cam.name = "cam";
  cam.eye = {0.5f, 0.5f, 3.f};
  cam.target = {0.5f, 0.5f, 0.f};
  s.cameras.push_back(cam);

  auto quad_point = [](glm::vec2 uv) { return glm::vec3(uv.x, uv.y, 0.f); };
  const glm::vec3 quad_b[4] = {{1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {4, 4, 4}};
  int k = 0;
  for (float v0 : {0.f, 0.5f})
    for (float u0 : {0.f, 0.5f}) {
      std::vector<glm::vec2> uv = {{u0, v0}, {u0 + 0.5f, v0}, {u0 + 0.5f, v0 + 0.5f}, {u0, v0 + 0.5f}};
      std::vector<glm::vec3> p;
      for (auto q : uv) p.push_back(quad_point(q));
      t.leaves.push_back(MakeLeaf(0, p, uv, quad_b[k++]));
    }
  auto tri_point = [](glm::vec2 uv) { return glm::vec3(2.f + uv.x, uv.y, 0.f); };
  struct TriLeaf {
    glm::vec2 o;
    float d;
    glm::vec3 b;
  };
  const TriLeaf tri[4] = {{{0, 0}, 0.5f, {10, 20, 30}},
                          {{0.5f, 0}, 0.5f, {12, 22, 32}},
                          {{0, 0.5f}, 0.5f, {14, 24, 34}},
                          {{0.5f, 0.5f}, -0.5f, {16, 26, 36}}};
  for (const TriLeaf& l : tri) {
    std::vector<glm::vec2> uv = {l.o, l.o + glm::vec2(l.d, 0), l.o + glm::vec2(0, l.d)};
    std::vector<glm::vec3> p;
    for (auto q : uv) p.push_back(tri_point(q));
    // A flipped leaf (d < 0) has the opposite winding in the domain; keep the
    // polygon's winding in the world by swapping two corners.
    if (l.d < 0) {
      std::swap(uv[1], uv[2]);
      std::swap(p[1], p[2]);
    }
    t.leaves.push_back(MakeLeaf(1, p, uv, l.b));
  }
  return t;
}

struct ReadBack {
  size_t triangles = 0;
  std::vector<glm::vec3> positions, radiosity, color;
};

std::vector<glm::vec3> ReadVec3(const tinygltf::Model& m, int accessor) {
  const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(accessor)];
  EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  EXPECT_EQ(a.type, TINYGLTF_TYPE_VEC3);
  const tinygltf::BufferView& v = m.bufferViews[static_cast<size_t>(a.bufferView)];
  const unsigned char* base = m.buffers[static_cast<size_t>(v.buffer)].data.data() + v.byteOffset + a.byteOffset;
  std::vector<glm::vec3> out(a.count);
  std::memcpy(out.data(), base, a.count * sizeof(glm::vec3));
  return out;
}

// Every primitive's vertices (attributes are per chunk, so each distinct
// POSITION accessor once) and its triangle count.
ReadBack ReadLit(const std::string& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = path.ends_with(".glb") ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                                         : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  EXPECT_TRUE(ok) << err;
  ReadBack r;
  std::map<int, bool> seen;
  for (const auto& mesh : model.meshes)
    for (const auto& prim : mesh.primitives) {
      r.triangles += model.accessors[static_cast<size_t>(prim.indices)].count / 3;
      const int pos = prim.attributes.at("POSITION");
      EXPECT_TRUE(prim.attributes.count("_RADIOSITY"));
      EXPECT_TRUE(prim.attributes.count("COLOR_0"));
      if (seen[pos]) continue;
      seen[pos] = true;
      auto p = ReadVec3(model, pos);
      auto b = ReadVec3(model, prim.attributes.at("_RADIOSITY"));
      auto c = ReadVec3(model, prim.attributes.at("COLOR_0"));
      EXPECT_EQ(p.size(), b.size());
      EXPECT_EQ(p.size(), c.size());
      r.positions.insert(r.positions.end(), p.begin(), p.end());
      r.radiosity.insert(r.radiosity.end(), b.begin(), b.end());
      r.color.insert(r.color.end(), c.begin(), c.end());
    }
  return r;
}

// The radiosity at the one vertex at `p` (failing if there is not exactly one).
glm::vec3 RadiosityAt(const ReadBack& r, glm::vec3 p) {
  int found = 0;
  glm::vec3 b(-1.f);
  for (size_t i = 0; i < r.positions.size(); ++i)
    if (glm::length(r.positions[i] - p) < 1e-6f) ++found, b = r.radiosity[i];
  EXPECT_EQ(found, 1) << "vertices at " << p.x << " " << p.y << " " << p.z;
  return b;
}

double TotalArea(const Scene& s) {
  double a = 0.0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    std::vector<glm::vec3> c;
    for (int i = 0; i < s.VertexCount(p); ++i) c.push_back(s.positions[s.polygons[p][static_cast<size_t>(i)]]);
    a += geometry::Area(c);
  }
  return a;
}

void ExpectNear(glm::vec3 a, glm::vec3 b) {
  EXPECT_NEAR(a.x, b.x, 1e-5f);
  EXPECT_NEAR(a.y, b.y, 1e-5f);
  EXPECT_NEAR(a.z, b.z, 1e-5f);
}

TEST_F(LitSceneTest, LeavesBecomePolygonsWithSharedVertexRadiosity) {
  TestCase t = MakeCase();
  FakeSolution solution(t.leaves);
  for (const char* name : {"lit.glb", "lit.gltf"}) {
    SCOPED_TRACE(name);
    const std::string path = Path(name);
    ASSERT_TRUE(WriteLitScene(t.scene, solution, path).ok());
    ReadBack r = ReadLit(path);
    // 4 quads (2 triangles each) + 4 triangles.
    EXPECT_EQ(r.triangles, 4u * 2u + 4u);
    // Vertices are shared within each polygon: 9 in the quad, 6 in the triangle.
    EXPECT_EQ(r.positions.size(), 9u + 6u);
    // The quad's centre: mean of its four equal-area leaves; a corner: its leaf.
    ExpectNear(RadiosityAt(r, {0.5f, 0.5f, 0.f}), glm::vec3(2.5f));
    ExpectNear(RadiosityAt(r, {0.f, 0.f, 0.f}), glm::vec3(1.f));
    ExpectNear(RadiosityAt(r, {1.f, 1.f, 0.f}), glm::vec3(4.f));
    ExpectNear(RadiosityAt(r, {0.5f, 0.f, 0.f}), glm::vec3(1.5f));
    // The triangle: corner (2,0,0) is leaf 0 only; the midpoint of its bottom
    // edge touches leaf 0, leaf 1 and the flipped middle leaf.
    ExpectNear(RadiosityAt(r, {2.f, 0.f, 0.f}), glm::vec3(10, 20, 30));
    ExpectNear(RadiosityAt(r, {2.5f, 0.f, 0.f}), (glm::vec3(10, 20, 30) + glm::vec3(12, 22, 32) +
                                                  glm::vec3(16, 26, 36)) / 3.f);
    for (glm::vec3 c : r.color)
      for (int i = 0; i < 3; ++i) {
        EXPECT_GE(c[i], 0.f);
        EXPECT_LE(c[i], 1.f);
      }
    // Exposure: the brightest non-emitter leaf (B = 4) maps to 1.
    bool some_one = false;
    for (size_t i = 0; i < r.positions.size(); ++i)
      if (r.positions[i].x < 1.5f && std::abs(r.color[i].x - 1.f) < 1e-6f) some_one = true;
    EXPECT_TRUE(some_one);

    Expected<Scene> back = LoadScene(path);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_NEAR(TotalArea(*back), TotalArea(t.scene), 1e-5);
    EXPECT_EQ(back->cameras.size(), 1u);
    size_t emitters = 0;
    for (size_t p = 0; p < back->polygon_count(); ++p) emitters += back->MaterialOf(p).IsEmitter() ? 1 : 0;
    EXPECT_GE(emitters, 1u);
  }
}

TEST_F(LitSceneTest, TJunctionTakesTheBiggerLeaf) {
  // The quad as one big left half and a 2x2-subdivided right half... in the
  // parameter domain: left [0, 0.5] x [0, 1], right quarters. The vertex
  // (0.5, 0.5) lies inside the big leaf's right edge.
  Scene s;
  const uint32_t m = s.AddMaterial(Material{});
  s.AddQuad(s.AddVertex({0, 0, 0}), s.AddVertex({1, 0, 0}), s.AddVertex({1, 1, 0}), s.AddVertex({0, 1, 0}), m);
  std::vector<LeafPatch> leaves;
  auto rect = [&](float u0, float v0, float du, float dv, float b) {
    std::vector<glm::vec2> uv = {{u0, v0}, {u0 + du, v0}, {u0 + du, v0 + dv}, {u0, v0 + dv}};
    std::vector<glm::vec3> p;
    for (auto q : uv) p.push_back(glm::vec3(q, 0.f));
    leaves.push_back(MakeLeaf(0, p, uv, glm::vec3(b)));
  };
  rect(0.f, 0.f, 0.5f, 1.f, 10.f);      // area 0.5
  rect(0.5f, 0.f, 0.5f, 0.5f, 2.f);     // area 0.25
  rect(0.5f, 0.5f, 0.5f, 0.5f, 4.f);    // area 0.25
  FakeSolution solution(leaves);
  const std::string path = Path("t.glb");
  ASSERT_TRUE(WriteLitScene(s, solution, path).ok());
  ReadBack r = ReadLit(path);
  // (0.5 * 10 + 0.25 * 2 + 0.25 * 4) / 1 = 6.5
  ExpectNear(RadiosityAt(r, {0.5f, 0.5f, 0.f}), glm::vec3(6.5f));
  ExpectNear(RadiosityAt(r, {0.5f, 0.f, 0.f}), glm::vec3((0.5f * 10.f + 0.25f * 2.f) / 0.75f));
}

TEST_F(LitSceneTest, DeterministicAndChunked) {
  TestCase t = MakeCase();
  FakeSolution solution(t.leaves);
  auto bytes = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  ASSERT_TRUE(WriteLitScene(t.scene, solution, Path("a.glb")).ok());
  ASSERT_TRUE(WriteLitScene(t.scene, solution, Path("b.glb")).ok());
  EXPECT_EQ(bytes(Path("a.glb")), bytes(Path("b.glb")));
  // One leaf polygon per chunk: every input polygon still in one chunk whole.
  ASSERT_TRUE(WriteLitScene(t.scene, solution, Path("c.glb"), 1).ok());
  ReadBack r = ReadLit(Path("c.glb"));
  EXPECT_EQ(r.triangles, 12u);
  EXPECT_EQ(r.positions.size(), 15u);
  Expected<Scene> back = LoadScene(Path("c.glb"));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_NEAR(TotalArea(*back), TotalArea(t.scene), 1e-5);
}

TEST_F(LitSceneTest, ChunksFollowTheMemoryBudget) {
  EXPECT_EQ(LitChunkPolygons(0), 65536u);  // no budget
  // A sixteenth of the budget, at kLitChunkBytesPerPolygon a leaf polygon.
  EXPECT_EQ(LitChunkPolygons(uint64_t{6} << 20), (uint64_t{6} << 20) / 16 / kLitChunkBytesPerPolygon);
  EXPECT_LT(LitChunkPolygons(uint64_t{16} << 20) * kLitChunkBytesPerPolygon, uint64_t{16} << 20 >> 3);
  EXPECT_EQ(LitChunkPolygons(uint64_t{1} << 20), 1024u);   // the least
  EXPECT_EQ(LitChunkPolygons(uint64_t{1} << 30), 65536u);  // the most
}

TEST_F(LitSceneTest, MissingDirectoryNamesThePathAndLeavesNothing) {
  TestCase t = MakeCase();
  FakeSolution solution(t.leaves);
  const std::string path = Path("no/such/dir/lit.glb");
  Status s = WriteLitScene(t.scene, solution, path);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  EXPECT_TRUE(Files().empty());
}

TEST_F(LitSceneTest, LeafOfAnotherSceneIsRefusedAndLeavesNothing) {
  TestCase t = MakeCase();
  std::vector<LeafPatch> leaves = t.leaves;
  leaves.back().polygon = 7;
  FakeSolution solution(leaves);
  const std::string path = Path("lit.glb");
  Status s = WriteLitScene(t.scene, solution, path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidInput);
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  EXPECT_TRUE(Files().empty());
}

TEST_F(LitSceneTest, SolvedCornellBox) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  auto solution = Solve(scene, SolverOptions{});
  ASSERT_TRUE(solution.ok()) << solution.status().message();
  size_t leaves = 0;
  (*solution)->ForEachLeaf([&](const LeafPatch&) { ++leaves; });
  const std::string path = Path("cornell_lit.glb");
  ASSERT_TRUE(WriteLitScene(scene, **solution, path).ok());

  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path)) << err;
  // Area-weighted mean radiosity over the light's triangles, from the vertex values.
  glm::dvec3 light_sum(0.0);
  double light_area = 0.0;
  glm::vec3 emission(0.f);
  size_t values = 0;
  for (const auto& mesh : model.meshes)
    for (const auto& prim : mesh.primitives) {
      auto p = ReadVec3(model, prim.attributes.at("POSITION"));
      auto b = ReadVec3(model, prim.attributes.at("_RADIOSITY"));
      for (glm::vec3 v : b) {
        ++values;
        for (int i = 0; i < 3; ++i) {
          EXPECT_TRUE(std::isfinite(v[i]));
          EXPECT_GE(v[i], 0.f);
        }
      }
      const tinygltf::Material& mat = model.materials[static_cast<size_t>(prim.material)];
      if (mat.emissiveFactor.empty() || mat.emissiveFactor[0] <= 0.0) continue;
      double strength = 1.0;
      if (auto it = mat.extensions.find("KHR_materials_emissive_strength"); it != mat.extensions.end())
        strength = it->second.Get("emissiveStrength").GetNumberAsDouble();
      emission = glm::vec3(glm::dvec3(mat.emissiveFactor[0], mat.emissiveFactor[1], mat.emissiveFactor[2]) *
                           strength * M_PI);
      const tinygltf::Accessor& ia = model.accessors[static_cast<size_t>(prim.indices)];
      const tinygltf::BufferView& iv = model.bufferViews[static_cast<size_t>(ia.bufferView)];
      std::vector<uint32_t> idx(ia.count);
      std::memcpy(idx.data(), model.buffers[0].data.data() + iv.byteOffset + ia.byteOffset, ia.count * 4);
      for (size_t k = 0; k + 2 < idx.size(); k += 3) {
        const double area = 0.5 * glm::length(glm::cross(glm::dvec3(p[idx[k + 1]] - p[idx[k]]),
                                                          glm::dvec3(p[idx[k + 2]] - p[idx[k]])));
        const glm::dvec3 mean = (glm::dvec3(b[idx[k]]) + glm::dvec3(b[idx[k + 1]]) + glm::dvec3(b[idx[k + 2]])) / 3.0;
        light_sum += area * mean;
        light_area += area;
      }
    }
  EXPECT_GT(values, 0u);
  ASSERT_GT(light_area, 0.0);
  const glm::dvec3 light_mean = light_sum / light_area;
  for (int i = 0; i < 3; ++i) EXPECT_GE(light_mean[i], static_cast<double>(emission[i]) * (1.0 - 1e-5));

  Expected<Scene> back = LoadScene(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_NEAR(TotalArea(*back), TotalArea(scene), 1e-4 * TotalArea(scene));
  EXPECT_GE(back->polygon_count(), scene.polygon_count());
  // Leaves across which the near field bends (the creases) are written as
  // up to three levels of quarters: more polygons than leaves, at most 64
  // to a leaf.
  EXPECT_GT(back->polygon_count(), leaves);
  EXPECT_LE(back->polygon_count(), 64 * leaves);
  EXPECT_EQ(back->cameras.size(), scene.cameras.size());
}

}  // namespace
}  // namespace hrad
