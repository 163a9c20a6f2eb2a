// SaveScene / GltfStreamWriter / LoadScene round trips, determinism, atomic writes.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <tuple>

#include <glm/geometric.hpp>

#include "gltf_fixture.h"
#include "scene/glb_file.h"
#include "scene/gltf_stream_writer.h"
#include "scene/procedural.h"
#include "scene/scene_sink.h"

namespace hrad::gltf_test {
namespace {

// Two quads (floor, lamp) and two triangles that share no edge, three
// materials (one an emitter brighter than radiance 1, one dimmer), one camera.
Scene TestScene() {
  Scene s;
  const uint32_t grey = s.AddMaterial({"grey", glm::vec3(0.5f, 0.4f, 0.3f), glm::vec3(0.f)});
  const uint32_t red = s.AddMaterial({"red", glm::vec3(0.7f, 0.1f, 0.1f), glm::vec3(0.5f, 0.25f, 0.f)});
  const uint32_t lamp = s.AddMaterial({"lamp", glm::vec3(0.f), glm::vec3(50.f, 40.f, 30.f)});
  auto v = [&](float x, float y, float z) { return s.AddVertex({x, y, z}); };
  s.AddQuad(v(0, 0, 0), v(2, 0, 0), v(2, 0, -2), v(0, 0, -2), grey);
  s.AddTriangle(v(0, 0, 0), v(0, 1, 0), v(0, 0, -1), red);
  s.AddQuad(v(0.5f, 2, -0.5f), v(0.5f, 2, -1.5f), v(1.5f, 2, -1.5f), v(1.5f, 2, -0.5f), lamp);
  s.AddTriangle(v(3, 0, 0), v(4, 0, 0), v(3, 1, 0), grey);
  s.cameras.push_back({"cam", {1, 1, 4}, {1, 1, 0}, {0, 1, 0}, 0.7f, 1.5f});
  return s;
}

// Each polygon as (material name, corner positions): compares scenes whatever
// the order of polygons and vertices.
using PolygonKey = std::tuple<std::string, std::vector<float>>;
std::vector<PolygonKey> Polygons(const Scene& s) {
  std::vector<PolygonKey> keys;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    std::vector<float> c;
    for (int i = 0; i < s.VertexCount(p); ++i)
      for (int k = 0; k < 3; ++k) c.push_back(s.positions[s.polygons[p][static_cast<size_t>(i)]][k]);
    keys.emplace_back(s.MaterialOf(p).name, c);
  }
  std::sort(keys.begin(), keys.end());
  return keys;
}

const Material* Find(const Scene& s, const std::string& name) {
  for (const auto& m : s.materials)
    if (m.name == name) return &m;
  return nullptr;
}

void ExpectNear(glm::vec3 a, glm::vec3 b, float tol = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, tol * std::max(1.f, std::abs(b.x)));
  EXPECT_NEAR(a.y, b.y, tol * std::max(1.f, std::abs(b.y)));
  EXPECT_NEAR(a.z, b.z, tol * std::max(1.f, std::abs(b.z)));
}

class GltfRoundTripTest : public GltfTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(GltfRoundTripTest, GivesBackTheScene) {
  const Scene in = TestScene();
  const std::string path = Path("scene" + GetParam());
  ASSERT_TRUE(SaveScene(in, path).ok());
  LoadReport report;
  auto out = LoadScene(path, {}, &report);
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_EQ(report.merged_quads, 2u);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
  EXPECT_EQ(Polygons(*out), Polygons(in));
  ASSERT_EQ(out->materials.size(), 3u);
  for (const auto& m : in.materials) {
    const Material* got = Find(*out, m.name);
    ASSERT_NE(got, nullptr) << m.name;
    ExpectNear(got->reflectance, m.reflectance);
    ExpectNear(got->emission, m.emission);  // E -> L = E/pi -> E
  }
  ASSERT_EQ(out->cameras.size(), 1u);
  const Camera& c = out->cameras[0];
  ExpectNear(c.eye, in.cameras[0].eye);
  ExpectNear(glm::normalize(c.target - c.eye), glm::normalize(in.cameras[0].target - in.cameras[0].eye));
  ExpectNear(c.up, in.cameras[0].up);
  EXPECT_FLOAT_EQ(c.yfov, 0.7f);
  EXPECT_FLOAT_EQ(c.aspect, 1.5f);
}

TEST_P(GltfRoundTripTest, WithoutMergingAQuadIsTwoTriangles) {
  const std::string path = Path("scene" + GetParam());
  ASSERT_TRUE(SaveScene(TestScene(), path).ok());
  LoadOptions options;
  options.merge_quads = false;
  LoadReport report;
  auto out = LoadScene(path, options, &report);
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_EQ(out->polygon_count(), 6u);
  EXPECT_EQ(report.merged_quads, 0u);
  for (size_t p = 0; p < out->polygon_count(); ++p) EXPECT_FALSE(out->IsQuad(p));
}

TEST_P(GltfRoundTripTest, SavingTwiceGivesTheSameBytes) {
  const std::string name = "scene" + GetParam();
  ASSERT_TRUE(SaveScene(TestScene(), Path(name)).ok());
  const Bytes first = Read(name);
  ASSERT_TRUE(SaveScene(TestScene(), Path(name)).ok());
  EXPECT_EQ(Read(name), first);
  EXPECT_FALSE(first.empty());
}

// A .glb's BIN chunk is read from the file through a window of
// LoadOptions::glb_window_bytes; whatever its size, the scene is the one the
// whole buffer in memory gives (a .gltf of the same JSON and bytes, which
// tinygltf loads whole, as it loaded every .glb before).
class GlbWindowTest : public GltfTest {
 protected:
  // A hall of a few thousand polygons in several chunks, as h.glb, and the
  // same file split into h.gltf + h.bin.
  void SetUp() override {
    GltfTest::SetUp();
    ASSERT_NO_FATAL_FAILURE(WriteTwoRoomHall("h.glb"));
    const Bytes glb = Read("h.glb");
    uint32_t json_length, bin_length;
    std::memcpy(&json_length, &glb[12], 4);
    std::memcpy(&bin_length, &glb[20 + json_length], 4);
    json j = json::parse(glb.begin() + 20, glb.begin() + 20 + json_length);
    ASSERT_EQ(j["buffers"].size(), 1u);
    j["buffers"][0]["uri"] = "h.bin";
    WriteGltf("h", j, Bytes(glb.begin() + 28 + json_length, glb.begin() + 28 + json_length + bin_length));
  }

  static void ExpectSameScene(const Scene& a, const Scene& b) {
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.polygons, b.polygons);
    EXPECT_EQ(a.polygon_material, b.polygon_material);
    ASSERT_EQ(a.materials.size(), b.materials.size());
    for (size_t i = 0; i < a.materials.size(); ++i) {
      EXPECT_EQ(a.materials[i].name, b.materials[i].name);
      EXPECT_EQ(a.materials[i].reflectance, b.materials[i].reflectance);
      EXPECT_EQ(a.materials[i].emission, b.materials[i].emission);
    }
    ASSERT_EQ(a.cameras.size(), b.cameras.size());
    for (size_t i = 0; i < a.cameras.size(); ++i) {
      EXPECT_EQ(a.cameras[i].eye, b.cameras[i].eye);
      EXPECT_EQ(a.cameras[i].target, b.cameras[i].target);
      EXPECT_EQ(a.cameras[i].up, b.cameras[i].up);
      EXPECT_EQ(a.cameras[i].yfov, b.cameras[i].yfov);
    }
  }
};

TEST_F(GlbWindowTest, AnyWindowGivesTheSceneOfTheWholeBuffer) {
  LoadReport whole_report;
  LoadOptions as_written;
  as_written.cutting_repairs = CuttingRepairs::kOff;  // the hall's furniture would be cut, with a warning
  auto whole = LoadScene(Path("h.gltf"), as_written, &whole_report);
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  EXPECT_GT(whole->polygon_count(), 1000u);
  // 0 is raised to the smallest window; 100 and 4100 are not multiples of
  // any element size, so elements start anywhere in a block.
  for (size_t window : {size_t{0}, size_t{100}, size_t{4100}, size_t{4} << 20}) {
    SCOPED_TRACE(window);
    LoadOptions options = as_written;
    options.glb_window_bytes = window;
    LoadReport report;
    auto streamed = LoadScene(Path("h.glb"), options, &report);
    ASSERT_TRUE(streamed.ok()) << streamed.status().message();
    ExpectSameScene(*streamed, *whole);
    EXPECT_EQ(report.merged_quads, whole_report.merged_quads);
    EXPECT_EQ(report.warnings, std::vector<std::string>{});
  }
}

TEST_F(GlbWindowTest, VertexRadiosityOfALitGlbIsReadThroughTheWindow) {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  ChunkAttributes attributes;
  for (int i = 0; i < 40; ++i) {
    const float x = static_cast<float>(i);
    s.AddQuad(s.AddVertex({x, 0, 0}), s.AddVertex({x + 1, 0, 0}), s.AddVertex({x + 1, 1, 0}), s.AddVertex({x, 1, 0}), m);
    for (int k = 0; k < 4; ++k) attributes.radiosity.push_back({x, static_cast<float>(k), 0.5f});
  }
  auto writer = GltfStreamWriter::Create(Path("lit.glb"));
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  ASSERT_TRUE((*writer)->AddChunk("strip", s, attributes).ok());
  ASSERT_TRUE((*writer)->Finish().ok());
  std::vector<glm::vec3> radiosity;
  LoadOptions options;
  options.vertex_radiosity = &radiosity;
  options.glb_window_bytes = 100;
  auto lit = LoadScene(Path("lit.glb"), options);
  ASSERT_TRUE(lit.ok()) << lit.status().message();
  EXPECT_EQ(lit->polygon_count(), 40u);
  EXPECT_EQ(radiosity, attributes.radiosity);
  EXPECT_EQ(radiosity.capacity(), radiosity.size());
}

// A lit scene is loaded as written: the repairs that cut polygons on new
// vertices (here a shelf through a wall) would leave those vertices without
// radiosity, so they are left out; the same scene read as an input is cut.
TEST_F(GlbWindowTest, ALitSceneIsNotCutWhereAnInputSceneIs) {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  s.AddQuad(s.AddVertex({0, 0, 1}), s.AddVertex({0, 1.5f, 1}), s.AddVertex({2, 1.5f, 1}), s.AddVertex({2, 0, 1}), m);
  s.AddQuad(s.AddVertex({0.5f, 0.5f, 0.5f}), s.AddVertex({0.5f, 0.5f, 1.5f}), s.AddVertex({1.5f, 0.5f, 1.5f}),
            s.AddVertex({1.5f, 0.5f, 0.5f}), m);
  ChunkAttributes attributes;
  for (int k = 0; k < 8; ++k) attributes.radiosity.push_back({static_cast<float>(k), 1.f, 2.f});
  for (const char* name : {"lit.glb", "plain.glb"}) {
    auto writer = GltfStreamWriter::Create(Path(name));
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    ASSERT_TRUE((*writer)->AddChunk("shelf", s, std::string(name) == "lit.glb" ? attributes : ChunkAttributes{}).ok());
    ASSERT_TRUE((*writer)->Finish().ok());
  }
  std::vector<glm::vec3> radiosity;
  LoadOptions options;
  options.vertex_radiosity = &radiosity;
  LoadReport report;
  auto lit = LoadScene(Path("lit.glb"), options, &report);
  ASSERT_TRUE(lit.ok()) << lit.status().message();
  EXPECT_EQ(lit->polygon_count(), 2u);
  EXPECT_EQ(radiosity.size(), lit->positions.size());
  EXPECT_EQ(report.warnings, std::vector<std::string>{});
  auto plain = LoadScene(Path("plain.glb"));
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_EQ(plain->polygon_count(), 4u);  // the shelf and the wall, each in two
}

// LoadOptions::vertex_radiosity_optional: a scene with no _RADIOSITY reads
// with the vector empty (refused without the option); one with it on some
// primitives and not on others is refused either way.
TEST_F(GlbWindowTest, VertexRadiosityCanBeOptionalButNotPartial) {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  s.AddQuad(s.AddVertex({0, 0, 0}), s.AddVertex({1, 0, 0}), s.AddVertex({1, 1, 0}), s.AddVertex({0, 1, 0}), m);
  auto plain = GltfStreamWriter::Create(Path("plain.glb"));
  ASSERT_TRUE(plain.ok());
  ASSERT_TRUE((*plain)->AddChunk("a", s, {}).ok());
  ASSERT_TRUE((*plain)->Finish().ok());
  ChunkAttributes lit;
  lit.radiosity.assign(4, glm::vec3(1.f));
  auto mixed = GltfStreamWriter::Create(Path("mixed.glb"));
  ASSERT_TRUE(mixed.ok());
  ASSERT_TRUE((*mixed)->AddChunk("lit", s, lit).ok());
  ASSERT_TRUE((*mixed)->AddChunk("plain", s, {}).ok());
  ASSERT_TRUE((*mixed)->Finish().ok());

  std::vector<glm::vec3> radiosity{glm::vec3(7.f)};
  LoadOptions options;
  options.vertex_radiosity = &radiosity;
  EXPECT_FALSE(LoadScene(Path("plain.glb"), options).ok());
  options.vertex_radiosity_optional = true;
  auto read = LoadScene(Path("plain.glb"), options);
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_EQ(read->polygon_count(), 1u);
  EXPECT_TRUE(radiosity.empty());
  auto partial = LoadScene(Path("mixed.glb"), options);
  ASSERT_FALSE(partial.ok());
  EXPECT_NE(partial.status().message().find("some primitives carry _RADIOSITY"), std::string::npos)
      << partial.status().message();
}

// GlbFile itself: the BIN chunk read element by element through a small
// window is the file's bytes, refilled once per window's worth.
TEST_F(GlbWindowTest, BinReadsAcrossBlockBoundariesAreTheFilesBytes) {
  const Bytes glb = Read("h.glb");
  auto file = GlbFile::Open(Path("h.glb"), 100);
  ASSERT_TRUE(file.ok()) << file.status().message();
  GlbFile& f = **file;
  ASSERT_TRUE(f.has_bin());
  const size_t bin_at = glb.size() - f.bin_length();
  EXPECT_EQ(f.json().size() + 28, bin_at);
  const size_t refills_before = f.refills();
  for (uint64_t at = 0; at + 12 <= f.bin_length(); at += 12)
    ASSERT_EQ(std::memcmp(f.Bin(at, 12), &glb[bin_at + at], 12), 0) << at;
  EXPECT_TRUE(f.status().ok());
  // Each refill starts at the element that did not fit: 100 bytes hold 8 elements.
  EXPECT_EQ(f.refills() - refills_before, (f.bin_length() / 12 + 7) / 8);
}

TEST_F(GlbWindowTest, FileCutShortAfterOpeningIsAReadError) {
  auto file = GlbFile::Open(Path("h.glb"), 100);
  ASSERT_TRUE(file.ok()) << file.status().message();
  const uint64_t bin_length = (*file)->bin_length();
  std::filesystem::resize_file(Path("h.glb"), std::filesystem::file_size(Path("h.glb")) - bin_length / 2);
  const unsigned char* p = (*file)->Bin(bin_length - 12, 12);
  EXPECT_EQ(std::count(p, p + 12, 0), 12);  // zeros, never garbage
  ASSERT_FALSE((*file)->status().ok());
  EXPECT_EQ((*file)->status().message().rfind(Path("h.glb"), 0), 0u) << (*file)->status().message();
  EXPECT_NE((*file)->status().message().find("read failed"), std::string::npos) << (*file)->status().message();
}

INSTANTIATE_TEST_SUITE_P(Formats, GltfRoundTripTest, ::testing::Values(".glb", ".gltf"),
                         [](const auto& p) { return p.param.substr(1); });

TEST_F(GltfTest, MaxPolygonsRefusesALargerSceneNamingTheFile) {
  const Scene scene = TestScene();
  ASSERT_TRUE(SaveScene(scene, Path("s.glb")).ok());
  auto whole = LoadScene(Path("s.glb"));
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  LoadOptions options;
  options.merge_quads = false;  // the count while reading: triangles
  options.max_polygons = 1;
  auto refused = LoadScene(Path("s.glb"), options);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(refused.status().message().find(Path("s.glb")), std::string::npos) << refused.status().message();
  EXPECT_NE(refused.status().message().find("more than 1 polygons"), std::string::npos) << refused.status().message();
}

TEST_F(GltfTest, GltfWritesItsBufferBesideIt) {
  ASSERT_TRUE(SaveScene(TestScene(), Path("my scene.gltf")).ok());
  EXPECT_EQ(Files(), (std::vector<std::string>{"my scene.bin", "my scene.gltf"}));
  const Bytes text = Read("my scene.gltf");
  const json j = json::parse(text.begin(), text.end());
  EXPECT_EQ(j["buffers"][0]["uri"], "my%20scene.bin");
  EXPECT_EQ(j["asset"]["generator"], "hrad");
  EXPECT_EQ(j["asset"]["version"], "2.0");
  EXPECT_EQ(j["extensionsUsed"], json::array({"KHR_materials_emissive_strength"}));
  // The lamp: L = E / pi, written as a normalised factor times a strength.
  for (const auto& m : j["materials"]) {
    EXPECT_EQ(m["pbrMetallicRoughness"]["metallicFactor"], 0.0);
    EXPECT_EQ(m["pbrMetallicRoughness"]["roughnessFactor"], 1.0);
    if (m["name"] == "lamp") {
      EXPECT_NEAR(m["emissiveFactor"][0].get<double>(), 1.0, 1e-12);
      EXPECT_NEAR(m["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"].get<double>(),
                  50.0 / std::numbers::pi, 1e-5);
    }
    if (m["name"] == "red") {
      EXPECT_FALSE(m.contains("extensions"));  // L <= 1: no strength
    }
  }
}

TEST_F(GltfTest, StreamWriterWritesRepeatedMaterialsOnce) {
  constexpr int kChunks = 40;
  auto writer = GltfStreamWriter::Create(Path("hall.glb"));
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  for (int c = 0; c < kChunks; ++c) {
    Scene room = TestScene();
    room.cameras.clear();
    for (auto& p : room.positions) p.x += 10.f * static_cast<float>(c);
    ASSERT_TRUE((*writer)->AddChunk("room" + std::to_string(c), room).ok());
  }
  ASSERT_TRUE((*writer)->AddCamera(TestScene().cameras[0]).ok());
  ASSERT_TRUE((*writer)->Finish().ok());
  EXPECT_FALSE((*writer)->AddChunk("late", TestScene()).ok());
  EXPECT_EQ(Files(), std::vector<std::string>{"hall.glb"});  // no temporary left

  LoadReport report;
  auto out = LoadScene(Path("hall.glb"), {}, &report);
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_EQ(out->materials.size(), 3u);
  EXPECT_EQ(out->polygon_count(), 4u * kChunks);
  EXPECT_EQ(report.merged_quads, 2u * kChunks);
  EXPECT_EQ(out->cameras.size(), 1u);
}

TEST_F(GltfTest, StreamWriterDestroyedWithoutFinishLeavesNothing) {
  {
    auto writer = GltfStreamWriter::Create(Path("x.glb"));
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE((*writer)->AddChunk("a", TestScene()).ok());
  }
  EXPECT_TRUE(Files().empty());
}

TEST_F(GltfTest, StreamWriterRefusesBadChunk) {
  auto writer = GltfStreamWriter::Create(Path("x.gltf"));
  ASSERT_TRUE(writer.ok());
  Scene bad = TestScene();
  bad.polygons[0][1] = 999;
  Status st = (*writer)->AddChunk("bad", bad);
  EXPECT_EQ(st.code(), StatusCode::kInvalidInput);
  EXPECT_NE(st.message().find("out of range"), std::string::npos) << st.message();
  EXPECT_FALSE((*writer)->Finish().ok());  // the error is sticky
  EXPECT_TRUE(Files().empty());
}

TEST_F(GltfTest, SaveRefusesUnknownExtension) {
  Status st = SaveScene(TestScene(), Path("x.obj"));
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("unknown extension"), std::string::npos) << st.message();
}

// A failed save leaves an existing file byte-identical and no temporaries.
class GltfAtomicWriteTest : public GltfTest {
 protected:
  void SetUp() override {
    GltfTest::SetUp();
    ASSERT_TRUE(SaveScene(TestScene(), Path("old.glb")).ok());
    old_ = Read("old.glb");
  }
  void ExpectOldFileIntact(const std::vector<std::string>& files) {
    EXPECT_EQ(Read("old.glb"), old_);
    EXPECT_EQ(Files(), files);
  }
  Bytes old_;
};

TEST_F(GltfAtomicWriteTest, InvalidSceneLeavesOldFile) {
  Scene bad = TestScene();
  bad.positions.pop_back();  // the last triangle now indexes past the end
  EXPECT_FALSE(SaveScene(bad, Path("old.glb")).ok());
  ExpectOldFileIntact({"old.glb"});
}

TEST_F(GltfAtomicWriteTest, FailedTemporaryLeavesOldFile) {
  // The output's temporary name is taken by a directory: the write fails late,
  // after the binary data is written.
  std::filesystem::create_directory(Path("old.glb.tmp"));
  Status st = SaveScene(TestScene(), Path("old.glb"));
  EXPECT_EQ(st.code(), StatusCode::kIoError);
  EXPECT_EQ(st.message().rfind(Path("old.glb"), 0), 0u) << st.message();
  ExpectOldFileIntact({"old.glb", "old.glb.tmp"});
}

TEST_F(GltfAtomicWriteTest, UnwritableDirectoryLeavesOldFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only directories";
  std::filesystem::permissions(dir_, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  EXPECT_EQ(SaveScene(TestScene(), Path("old.glb")).code(), StatusCode::kIoError);
  std::filesystem::permissions(dir_, std::filesystem::perms::owner_all);
  ExpectOldFileIntact({"old.glb"});
}

}  // namespace
}  // namespace hrad::gltf_test
