// LoadScene on valid input beyond what the writer produces: primitive modes,
// node transforms, scenes, default and textured materials.
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "gltf_fixture.h"

namespace hrad::gltf_test {
namespace {

class GltfPrimitivesTest : public GltfTest {
 protected:
  Expected<Scene> Load(const MiniModel& m, bool merge_quads = true) {
    LoadOptions options;
    options.merge_quads = merge_quads;
    report_ = {};
    return LoadScene(WriteGltf("case", m.j, m.bin), options, &report_);
  }
  // Replaces the indices (accessor 1, view 1) with `indices` and sets `mode`.
  static void SetIndices(MiniModel& m, std::initializer_list<uint32_t> indices, int mode) {
    m.bin.resize(48);
    for (uint32_t i : indices) Append(m.bin, i);
    m.j["accessors"][1]["count"] = indices.size();
    m.j["bufferViews"][1]["byteLength"] = 4 * indices.size();
    m.j["buffers"][0]["byteLength"] = m.bin.size();
    m.j["meshes"][0]["primitives"][0]["mode"] = mode;
  }
  bool HasWarning(const std::string& phrase) const {
    for (const auto& w : report_.warnings)
      if (w.find(phrase) != std::string::npos) return true;
    return false;
  }
  LoadReport report_;
};

std::vector<glm::vec3> Corners(const Scene& s, size_t p) {
  std::vector<glm::vec3> c;
  for (int i = 0; i < s.VertexCount(p); ++i) c.push_back(s.positions[s.polygons[p][static_cast<size_t>(i)]]);
  return c;
}

double TotalArea(const Scene& s) {
  double a = 0;
  for (size_t p = 0; p < s.polygon_count(); ++p) a += geometry::Area(Corners(s, p));
  return a;
}

void ExpectAllFacing(const Scene& s, glm::vec3 n) {
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const glm::vec3 got = geometry::Normal(Corners(s, p));
    EXPECT_NEAR(glm::dot(got, n), 1.f, 1e-5f) << "polygon " << p;
  }
}

TEST_F(GltfPrimitivesTest, MiniModelIsOneQuad) {
  auto s = Load(MakeMiniModel("case"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->polygon_count(), 1u);
  EXPECT_TRUE(s->IsQuad(0));
  EXPECT_EQ(report_.merged_quads, 1u);
  EXPECT_NEAR(s->materials[0].reflectance.x, 0.5f, 1e-7f);
}

TEST_F(GltfPrimitivesTest, LinesArePassedOverWithAWarning) {
  MiniModel m = MakeMiniModel("case");
  json lines = m.j["meshes"][0]["primitives"][0];
  lines["mode"] = 1;
  m.j["meshes"][0]["primitives"].push_back(lines);
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->polygon_count(), 1u);
  EXPECT_TRUE(HasWarning("skipped 1 primitive(s) of mode POINTS or LINES"));
}

TEST_F(GltfPrimitivesTest, TriangleStripBecomesTriangles) {
  MiniModel m = MakeMiniModel("case");
  SetIndices(m, {0, 1, 3, 2}, 5);
  auto s = Load(m, /*merge_quads=*/false);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->polygon_count(), 2u);
  EXPECT_NEAR(TotalArea(*s), 1.0, 1e-6);
  ExpectAllFacing(*s, {0, 0, 1});
  auto merged = Load(m);
  ASSERT_TRUE(merged.ok());
  EXPECT_EQ(merged->polygon_count(), 1u);
  EXPECT_NEAR(TotalArea(*merged), 1.0, 1e-6);
}

TEST_F(GltfPrimitivesTest, TriangleStripDropsStitchingTriangles) {
  MiniModel m = MakeMiniModel("case");
  SetIndices(m, {0, 1, 3, 3, 3, 2}, 5);  // degenerate joins, as strips use
  auto s = Load(m, false);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->polygon_count(), 1u);
  EXPECT_TRUE(report_.warnings.empty());
}

TEST_F(GltfPrimitivesTest, TriangleFanBecomesTriangles) {
  MiniModel m = MakeMiniModel("case");
  SetIndices(m, {0, 1, 2, 3}, 6);
  auto s = Load(m, false);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->polygon_count(), 2u);
  EXPECT_NEAR(TotalArea(*s), 1.0, 1e-6);
  ExpectAllFacing(*s, {0, 0, 1});
  auto merged = Load(m);
  ASSERT_TRUE(merged.ok());
  ASSERT_EQ(merged->polygon_count(), 1u);
  EXPECT_TRUE(merged->IsQuad(0));
}

TEST_F(GltfPrimitivesTest, NonIndexedTriangles) {
  MiniModel m = MakeMiniModel("case");
  m.j["meshes"][0]["primitives"][0].erase("indices");
  m.j["accessors"][0]["count"] = 3;
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->polygon_count(), 1u);
  EXPECT_NEAR(TotalArea(*s), 0.5, 1e-6);
}

// T * R * S: scale 2, a quarter turn about +z, then a move by (1, 2, 3).
void ExpectTransformed(const Scene& s) {
  ASSERT_EQ(s.polygon_count(), 1u);
  EXPECT_NEAR(TotalArea(s), 4.0, 1e-5);
  const glm::vec3 p1 = s.positions[1];  // (1, 0, 0) -> (2, 0, 0) -> (0, 2, 0) -> (1, 4, 3)
  EXPECT_NEAR(p1.x, 1.f, 1e-5f);
  EXPECT_NEAR(p1.y, 4.f, 1e-5f);
  EXPECT_NEAR(p1.z, 3.f, 1e-5f);
  ExpectAllFacing(s, {0, 0, 1});
}

TEST_F(GltfPrimitivesTest, NodeTrsIsApplied) {
  MiniModel m = MakeMiniModel("case");
  const double h = std::sqrt(0.5);
  m.j["nodes"][0]["translation"] = {1, 2, 3};
  m.j["nodes"][0]["rotation"] = {0, 0, h, h};
  m.j["nodes"][0]["scale"] = {2, 2, 2};
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ExpectTransformed(*s);
}

TEST_F(GltfPrimitivesTest, NodeMatrixIsApplied) {
  MiniModel m = MakeMiniModel("case");
  m.j["nodes"][0]["matrix"] = {0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1};  // column-major
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ExpectTransformed(*s);
}

TEST_F(GltfPrimitivesTest, TransformsComposeThroughTheHierarchy) {
  MiniModel m = MakeMiniModel("case");
  const double h = std::sqrt(0.5);
  m.j["nodes"] = json::array({{{"translation", {1, 2, 3}}, {"children", {1}}},
                              {{"rotation", {0, 0, h, h}}, {"children", {2}}},
                              {{"scale", {2, 2, 2}}, {"mesh", 0}}});
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ExpectTransformed(*s);
}

TEST_F(GltfPrimitivesTest, MirroringTransformFlipsWinding) {
  MiniModel m = MakeMiniModel("case");
  m.j["nodes"][0]["scale"] = {-1, 1, 1};
  auto s = Load(m, false);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->polygon_count(), 2u);
  ExpectAllFacing(*s, {0, 0, 1});  // the mirror image of a +z face still faces +z
}

TEST_F(GltfPrimitivesTest, WithoutScenesAllRootNodesAreLoaded) {
  MiniModel m = MakeMiniModel("case");
  m.j.erase("scene");
  m.j.erase("scenes");
  m.j["nodes"] = json::array({{{"mesh", 0}}, {{"mesh", 0}, {"translation", {5, 0, 0}}, {"children", {2}}},
                              {{"mesh", 0}, {"translation", {5, 0, 0}}}});
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->polygon_count(), 3u);
}

TEST_F(GltfPrimitivesTest, OnlyTheDefaultSceneIsLoaded) {
  MiniModel m = MakeMiniModel("case");
  m.j["nodes"].push_back({{"mesh", 0}, {"translation", {5, 0, 0}}});
  m.j["scenes"] = json::array({{{"nodes", {0}}}, {{"nodes", {0, 1}}}});
  m.j["scene"] = 1;
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->polygon_count(), 2u);
}

TEST_F(GltfPrimitivesTest, PrimitiveWithoutMaterialGetsDefault) {
  MiniModel m = MakeMiniModel("case");
  m.j["meshes"][0]["primitives"][0].erase("material");
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->materials.size(), 1u);
  EXPECT_FLOAT_EQ(s->materials[0].reflectance.y, 0.8f);
  EXPECT_TRUE(HasWarning("default diffuse"));
}

TEST_F(GltfPrimitivesTest, EmissionIsPiTimesRadiance) {
  MiniModel m = MakeMiniModel("case");
  m.j["materials"][0]["emissiveFactor"] = {1.0, 0.5, 0.0};
  m.j["materials"][0]["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] = 4.0;
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_NEAR(s->materials[0].emission.x, 4.0 * std::numbers::pi, 1e-5);
  EXPECT_NEAR(s->materials[0].emission.y, 2.0 * std::numbers::pi, 1e-5);
}

TEST_F(GltfPrimitivesTest, PerspectiveCameraOfANode) {
  MiniModel m = MakeMiniModel("case");
  const double h = std::sqrt(0.5);  // a quarter turn about +y: -z turns to -x
  m.j["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}}});
  m.j["nodes"].push_back({{"camera", 0}, {"name", "view"}, {"translation", {4, 1, 0}}, {"rotation", {0, h, 0, h}}});
  m.j["scenes"][0]["nodes"] = {0, 1};
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->cameras.size(), 1u);
  const Camera& c = s->cameras[0];
  EXPECT_EQ(c.name, "view");
  EXPECT_NEAR(glm::length(c.eye - glm::vec3(4, 1, 0)), 0.f, 1e-6f);
  EXPECT_NEAR(glm::length(c.target - c.eye - glm::vec3(-1, 0, 0)), 0.f, 1e-6f);
  EXPECT_NEAR(glm::length(c.up - glm::vec3(0, 1, 0)), 0.f, 1e-6f);
  EXPECT_FLOAT_EQ(c.yfov, 0.5f);
  EXPECT_FLOAT_EQ(c.aspect, 1.f);  // aspectRatio absent: the default
}

// A 2x1 24-bit BMP (stb_image reads it): bottom-up rows of BGR, padded to 4.
Bytes Bmp2x1(std::array<uint8_t, 3> left, std::array<uint8_t, 3> right) {
  Bytes b = {'B', 'M'};
  Append(b, uint32_t{14 + 40 + 8});
  Append(b, uint32_t{0});
  Append(b, uint32_t{14 + 40});
  Append(b, uint32_t{40});
  Append(b, int32_t{2});
  Append(b, int32_t{1});
  Append(b, uint16_t{1});
  Append(b, uint16_t{24});
  for (int i = 0; i < 6; ++i) Append(b, uint32_t{0});
  for (const auto& px : {left, right}) b.insert(b.end(), {px[2], px[1], px[0]});
  b.insert(b.end(), {0, 0});
  return b;
}

TEST_F(GltfPrimitivesTest, TextureAverageIsLinearTimesFactor) {
  MiniModel m = MakeMiniModel("case");
  Write("tex.bmp", Bmp2x1({255, 188, 0}, {0, 188, 255}));
  m.j["images"] = json::array({{{"uri", "tex.bmp"}}});
  m.j["textures"] = json::array({{{"source", 0}}});
  m.j["materials"][0]["pbrMetallicRoughness"] = {{"baseColorFactor", {0.8, 0.8, 0.8, 1.0}},
                                                {"baseColorTexture", {{"index", 0}}}};
  auto s = Load(m);
  ASSERT_TRUE(s.ok()) << s.status().message();
  const glm::vec3 r = s->materials[0].reflectance;
  // sRGB 255 and 0 average to linear 0.5; sRGB 188 is linear 0.5029.
  EXPECT_NEAR(r.x, 0.8 * 0.5, 1e-4);
  EXPECT_NEAR(r.y, 0.8 * 0.50289, 1e-4);
  EXPECT_NEAR(r.z, 0.8 * 0.5, 1e-4);
}

// tinygltf decodes an image in a buffer view of the BIN chunk from its copy
// of the buffer, so such a .glb is loaded whole, as before.
TEST_F(GltfPrimitivesTest, GlbWithAnImageInItsBinChunk) {
  MiniModel m = MakeMiniModel("case");
  const Bytes bmp = Bmp2x1({255, 188, 0}, {0, 188, 255});
  m.bin.insert(m.bin.end(), bmp.begin(), bmp.end());
  m.j["buffers"][0]["byteLength"] = m.bin.size();
  m.j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 72}, {"byteLength", bmp.size()}});
  m.j["images"] = json::array({{{"bufferView", 2}, {"mimeType", "image/bmp"}}});
  m.j["textures"] = json::array({{{"source", 0}}});
  m.j["materials"][0]["pbrMetallicRoughness"] = {{"baseColorFactor", {0.8, 0.8, 0.8, 1.0}},
                                                {"baseColorTexture", {{"index", 0}}}};
  Write("tex.glb", MiniGlb(m));
  auto s = LoadScene(Path("tex.glb"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->polygon_count(), 1u);
  EXPECT_NEAR(s->materials[0].reflectance.x, 0.8 * 0.5, 1e-4);
  EXPECT_NEAR(s->materials[0].reflectance.y, 0.8 * 0.50289, 1e-4);
}

TEST_F(GltfPrimitivesTest, TextureWithoutImageIsAnError) {
  MiniModel m = MakeMiniModel("case");
  m.j["textures"] = json::array({json::object()});
  m.j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  auto s = Load(m);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("texture 0 has no image"), std::string::npos) << s.status().message();
}

}  // namespace
}  // namespace hrad::gltf_test
