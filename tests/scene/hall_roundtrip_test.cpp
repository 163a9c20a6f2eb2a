// Halls through glTF and back: the reader (merge_quads on, the default) must
// give back exactly the polygons the generator delivered. The writer splits
// each quad into two triangles and the reader merges consecutive coplanar
// pairs, so the generator's own triangles must never be merged on the way
// (MeshBuilder emits fans so that no two consecutive triangles share an edge)
// and its quads must still pass IsPlanarConvexQuad once stored as float far
// from the origin.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "geometry/polygon.h"
#include "gltf_fixture.h"
#include "scene/gltf_stream_writer.h"
#include "scene/mesh_builder.h"
#include "scene/procedural.h"
#include "scene/scene_sink.h"

namespace hrad::gltf_test {
namespace {

double PolygonArea(const Scene& s, size_t p) {
  glm::vec3 c[4];
  for (int i = 0; i < s.VertexCount(p); ++i) c[i] = s.positions[s.polygons[p][static_cast<size_t>(i)]];
  return geometry::Area(std::span<const glm::vec3>(c, static_cast<size_t>(s.VertexCount(p))));
}

struct Totals {
  uint64_t polygons = 0, quads = 0;
  double area = 0.0;
  void Add(const Scene& s) {
    for (size_t p = 0; p < s.polygon_count(); ++p) {
      ++polygons;
      quads += s.IsQuad(p);
      area += PolygonArea(s, p);
    }
  }
};

// Counts what the generator delivers and passes it on.
class TeeSink final : public SceneSink {
 public:
  explicit TeeSink(SceneSink& next) : next_(next) {}
  Status AddChunk(const std::string& name, const Scene& chunk) override {
    delivered.Add(chunk);
    return next_.AddChunk(name, chunk);
  }
  Status AddCamera(const Camera& camera) override { return next_.AddCamera(camera); }
  Totals delivered;

 private:
  SceneSink& next_;
};

class HallRoundTripTest : public GltfTest {
 protected:
  // Streams the hall to a .glb and reads it back; compares counts and area.
  void StreamAndReadBack(const HallParams& params, const std::string& label) {
    const std::string path = Path(label + ".glb");
    auto writer = GltfStreamWriter::Create(path);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    TeeSink tee(**writer);
    Status st = GenerateHall(params, tee);
    ASSERT_TRUE(st.ok()) << st.message();
    st = (*writer)->Finish();
    ASSERT_TRUE(st.ok()) << st.message();
    CompareWithFile(tee.delivered, path, label);
  }

  void CompareWithFile(const Totals& delivered, const std::string& path, const std::string& label) {
    LoadReport report;
    LoadOptions options;
    options.cutting_repairs = CuttingRepairs::kOff;  // the file as written: the furniture's pierced parts stay whole
    auto scene = LoadScene(path, options, &report);
    ASSERT_TRUE(scene.ok()) << scene.status().message();
    Totals back;
    back.Add(*scene);
    std::printf("%s: delivered %llu polygons (%llu quads), read back %llu (%llu quads, %zu merged), %zu warnings\n",
                label.c_str(), static_cast<unsigned long long>(delivered.polygons),
                static_cast<unsigned long long>(delivered.quads), static_cast<unsigned long long>(back.polygons),
                static_cast<unsigned long long>(back.quads), report.merged_quads, report.warnings.size());
    EXPECT_EQ(back.polygons, delivered.polygons) << label;
    EXPECT_EQ(back.quads, delivered.quads) << label;
    EXPECT_EQ(report.merged_quads, delivered.quads) << label;
    EXPECT_NEAR(back.area, delivered.area, 1e-4 * delivered.area) << label;
    for (const std::string& w : report.warnings) ADD_FAILURE() << label << ": " << w;
  }
};

// Each curved shape alone, with even and odd tessellations (odd cylinders
// have triangle caps, even ones quad caps), 300 m from the origin.
TEST_F(HallRoundTripTest, CurvedShapesReadBackPolygonForPolygon) {
  for (uint32_t n : {5u, 6u, 7u, 8u, 9u, 12u, 31u, 40u}) {
    Scene s;
    s.AddMaterial({"m", glm::vec3(0.5f), glm::vec3(0.f)});
    MeshBuilder mb(s);
    mb.Cylinder({300.0, 0.75, 300.0}, 0.06, 0.2, n, 0, kCapTop | kCapBottom);
    mb.Sphere({300.3, 0.85, 300.0}, 0.05, n, std::max(2u, n / 2), 0);
    Totals delivered;
    delivered.Add(s);
    ASSERT_EQ(delivered.polygons, CylinderPolygonCount(n, kCapTop | kCapBottom) +
                                      SpherePolygonCount(n, std::max(2u, n / 2)));
    const std::string label = "shapes_" + std::to_string(n);
    Status st = SaveScene(s, Path(label + ".glb"));
    ASSERT_TRUE(st.ok()) << st.message();
    CompareWithFile(delivered, Path(label + ".glb"), label);
  }
}

TEST_F(HallRoundTripTest, SmallHallReadsBackPolygonForPolygon) {
  HallParams params;
  params.rooms_x = params.rooms_z = 2;
  StreamAndReadBack(params, "small");
}

TEST_F(HallRoundTripTest, SmallHallThroughSaveScene) {
  // The whole hall collected into one Scene and written in one chunk: one
  // primitive per material over every room's shapes.
  HallParams params;
  params.rooms_x = params.rooms_z = 2;
  SceneCollector collector;
  ASSERT_TRUE(GenerateHall(params, collector).ok());
  Totals delivered;
  delivered.Add(collector.scene());
  const std::string path = Path("small_saved.glb");
  Status st = SaveScene(collector.scene(), path);
  ASSERT_TRUE(st.ok()) << st.message();
  CompareWithFile(delivered, path, "small via SaveScene");
}

TEST_F(HallRoundTripTest, PresetSHReadsBackPolygonForPolygon) {
  HallParams params;
  params.preset = HallPreset::kSH;
  StreamAndReadBack(params, "SH");
}

}  // namespace
}  // namespace hrad::gltf_test
