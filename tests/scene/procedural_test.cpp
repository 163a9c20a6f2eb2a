// Procedural scenes: the Cornell box's published geometry, the furnace's
// closure, the halls' polygon counts, determinism and streaming, hard cases.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hrad/scene.h"
#include "scene/mesh_builder.h"
#include "scene/procedural.h"

namespace hrad {
namespace {

std::vector<glm::vec3> Corners(const Scene& s, size_t p) {
  std::vector<glm::vec3> c;
  for (int i = 0; i < s.VertexCount(p); ++i) c.push_back(s.positions[s.polygons[p][i]]);
  return c;
}
glm::vec3 NormalOf(const Scene& s, size_t p) { return geometry::Normal(Corners(s, p)); }
glm::vec3 CentroidOf(const Scene& s, size_t p) { return geometry::Centroid(Corners(s, p)); }
double AreaOf(const Scene& s, size_t p) { return geometry::Area(Corners(s, p)); }

// Validates a copy and expects no errors and no repairs but `pierced`
// polygons cut along a wall they pass through and `covered` ones cut around
// a polygon just in front (the Cornell box's ceiling around its light).
void ExpectValidUnrepaired(const Scene& scene, const std::string& what, size_t pierced = 0, size_t covered = 0) {
  Scene copy = scene;
  ValidationReport rep;
  Status st = ValidateScene(copy, what, &rep);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(rep.dropped_zero_area, 0u) << what;
  EXPECT_EQ(rep.split_nonplanar_quads, 0u) << what;
  EXPECT_EQ(rep.cut_coplanar_overlaps, 0u) << what;
  EXPECT_EQ(rep.cut_pierced_polygons, pierced) << what;
  EXPECT_EQ(rep.cut_covered, covered) << what;
  if (pierced == 0 && covered == 0) {
    EXPECT_EQ(copy.polygon_count(), scene.polygon_count()) << what;
  }
}

// A hall's room or rooms: valid, and nothing repaired but furniture whose
// parts pass through each other (a chair's back through its seat, a
// shelf's boards into its sides), which ValidateScene cuts
// (scene/pierced_polygons.h): some, under 1/40 of the polygons.
void ExpectValidFurnished(const Scene& scene, const std::string& what) {
  Scene copy = scene;
  ValidationReport rep;
  ASSERT_TRUE(ValidateScene(copy, what, &rep).ok()) << what;
  EXPECT_GT(rep.cut_pierced_polygons, 0u) << what;
  EXPECT_LT(rep.cut_pierced_polygons, scene.polygon_count() / 40) << what;
  ExpectValidUnrepaired(scene, what, rep.cut_pierced_polygons);
}

// Every directed edge appears once and its reverse once: a closed,
// consistently oriented surface.
bool IsClosedByIndex(const Scene& s) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const int n = s.VertexCount(p);
    for (int i = 0; i < n; ++i) ++directed[{s.polygons[p][i], s.polygons[p][(i + 1) % n]}];
  }
  for (const auto& [edge, count] : directed) {
    if (count != 1) return false;
    auto it = directed.find({edge.second, edge.first});
    if (it == directed.end() || it->second != 1) return false;
  }
  return true;
}

double MaterialArea(const Scene& s, const std::string& name) {
  double a = 0;
  for (size_t p = 0; p < s.polygon_count(); ++p)
    if (s.MaterialOf(p).name == name) a += AreaOf(s, p);
  return a;
}

// ---- MeshBuilder -------------------------------------------------------------

TEST(MeshBuilderTest, PortableSinCosMatchesTheLibrary) {
  for (double a = -20.0; a <= 20.0; a += 0.0137) {
    double s, c;
    PortableSinCos(a, &s, &c);
    EXPECT_NEAR(s, std::sin(a), 1e-11) << a;
    EXPECT_NEAR(c, std::cos(a), 1e-11) << a;
  }
}

TEST(MeshBuilderTest, ShapesAreClosedAndFaceOutward) {
  struct Case {
    const char* name;
    void (*build)(MeshBuilder&);
    uint32_t polygons;
    glm::vec3 centre;
  };
  const Case cases[] = {
      {"box", [](MeshBuilder& mb) { mb.Box({1, 2, 3}, {2, 4, 7}, 0); }, BoxPolygonCount(0), {1.5f, 3.f, 5.f}},
      {"cylinder", [](MeshBuilder& mb) { mb.Cylinder({1, 0, 1}, 0.5, 2.0, 12, 0, kCapTop | kCapBottom); },
       CylinderPolygonCount(12, kCapTop | kCapBottom), {1.f, 1.f, 1.f}},
      {"sphere", [](MeshBuilder& mb) { mb.Sphere({0, 1, 0}, 0.3, 10, 5, 0); }, SpherePolygonCount(10, 5),
       {0.f, 1.f, 0.f}},
      {"odd cylinder", [](MeshBuilder& mb) { mb.Cylinder({1, 0, 1}, 0.5, 2.0, 9, 0, kCapTop | kCapBottom); },
       CylinderPolygonCount(9, kCapTop | kCapBottom), {1.f, 1.f, 1.f}},
  };
  for (const Case& c : cases) {
    Scene s;
    s.AddMaterial({"m", glm::vec3(0.5f), glm::vec3(0.f)});
    MeshBuilder mb(s);
    c.build(mb);
    EXPECT_EQ(s.polygon_count(), c.polygons) << c.name;
    if (std::string(c.name).find("cylinder") == std::string::npos) {
      EXPECT_TRUE(IsClosedByIndex(s)) << c.name;
    }
    for (size_t p = 0; p < s.polygon_count(); ++p)
      EXPECT_GT(glm::dot(NormalOf(s, p), CentroidOf(s, p) - c.centre), 0.f) << c.name << " polygon " << p;
    ExpectValidUnrepaired(s, c.name);
  }
}

TEST(MeshBuilderTest, FramesTurnWithoutMirroring) {
  for (int k = 0; k < 4; ++k) {
    const Frame f = Frame::QuarterTurns({1, 0, 2}, k).Then(Frame::Yawed({0.5, 0, 0}, 0.3));
    const glm::dvec3 z = glm::cross(f.XAxis(), glm::dvec3(0, 1, 0));
    EXPECT_NEAR(glm::length(z - f.ZAxis()), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(f.XAxis()), 1.0, 1e-12);
  }
  EXPECT_EQ(Frame::QuarterTurns({0, 0, 0}, 1).ToWorld({1, 0, 0}), glm::dvec3(0, 0, 1));
}

// ---- Cornell box -------------------------------------------------------------

TEST(CornellBoxTest, PublishedGeometryAndMaterials) {
  Scene s = MakeCornellBox();
  ExpectValidUnrepaired(s, "cornell", 0, 1);  // the ceiling around the light 0.1 mm below it
  // 5 room quads + light + 10 box quads; the non-planar ones become two triangles.
  size_t quads = 0, triangles = 0;
  for (size_t p = 0; p < s.polygon_count(); ++p) (s.IsQuad(p) ? quads : triangles)++;
  EXPECT_EQ(quads + triangles / 2, 16u);
  EXPECT_EQ(triangles % 2, 0u);
  // Only the red wall's published corners are off a plane (x runs 552.8 -> 549.6
  // along the floor but 556 along the ceiling): it alone becomes two triangles.
  EXPECT_EQ(s.polygon_count(), 17u);
  EXPECT_EQ(triangles, 2u);

  // Areas from the published corners (mm^2 -> m^2): trapezoids and box sides.
  constexpr double kMm2 = 1e-6;
  const double floor = 0.5 * (552.8 + 549.6) * 559.2, ceiling = 556.0 * 559.2;
  const double back = 0.5 * (549.6 + 556.0) * 548.8;
  auto edge = [](double x0, double z0, double x1, double z1) { return std::hypot(x1 - x0, z1 - z0); };
  const double short_sides = 165.0 * (edge(290, 114, 240, 272) + edge(130, 65, 290, 114) +
                                      edge(82, 225, 130, 65) + edge(240, 272, 82, 225));
  const double tall_sides = 330.0 * (edge(423, 247, 472, 406) + edge(472, 406, 314, 456) +
                                     edge(314, 456, 265, 296) + edge(265, 296, 423, 247));
  // Tops: the shoelace formula on the published (x, z) corners.
  auto shoelace = [](std::initializer_list<std::pair<double, double>> pts) {
    std::vector<std::pair<double, double>> v(pts);
    double a = 0;
    for (size_t i = 0; i < v.size(); ++i)
      a += v[i].first * v[(i + 1) % v.size()].second - v[(i + 1) % v.size()].first * v[i].second;
    return 0.5 * std::abs(a);
  };
  const double short_top = shoelace({{130, 65}, {82, 225}, {240, 272}, {290, 114}});
  const double tall_top = shoelace({{423, 247}, {265, 296}, {314, 456}, {472, 406}});
  const double white = floor + ceiling + back + short_sides + tall_sides + short_top + tall_top;
  EXPECT_NEAR(MaterialArea(s, "white"), white * kMm2, 1e-3 * white * kMm2);
  EXPECT_NEAR(MaterialArea(s, "white"), 1.31, 0.01);  // sanity: floor, ceiling, back ~0.31 m^2 each + boxes
  EXPECT_NEAR(MaterialArea(s, "green"), 559.2 * 548.8 * kMm2, 1e-5);
  const double red_len = std::hypot(3.2, 559.2), red_h = std::hypot(3.2, 548.8);  // ~a parallelogram
  EXPECT_NEAR(MaterialArea(s, "red"), red_len * red_h * kMm2, 2e-3);
  EXPECT_NEAR(MaterialArea(s, "light"), 130.0 * 105.0 * kMm2, 1e-7);
  EXPECT_NEAR(floor * kMm2, 0.3082, 1e-3);

  // Camera of the published setup.
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_NEAR(s.cameras[0].yfov, 2.0 * std::atan(12.5 / 35.0), 1e-6);
  EXPECT_NEAR(s.cameras[0].eye.z, -0.8f, 1e-6f);
  EXPECT_GT(s.cameras[0].target.z, s.cameras[0].eye.z);
}

TEST(CornellBoxTest, NormalsPointIntoTheRoomAndTheLightDown) {
  Scene s = MakeCornellBox();
  const glm::vec3 room_centre(0.278f, 0.2744f, 0.2796f);
  const glm::vec3 short_centre(0.186f, 0.0825f, 0.169f), tall_centre(0.3685f, 0.165f, 0.351f);
  int emitters = 0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const glm::vec3 n = NormalOf(s, p), c = CentroidOf(s, p);
    float max_y = 0.f;
    for (const auto& v : Corners(s, p)) max_y = std::max(max_y, v.y);
    const bool in_box_footprint = c.x > 0.05f && c.x < 0.5f && c.z > 0.03f && c.z < 0.5f;
    if (in_box_footprint && max_y < 0.34f && max_y > 0.f) {
      // A box face: it points away from its box, into the room's free space.
      const glm::vec3 box = max_y < 0.2f ? short_centre : tall_centre;
      EXPECT_GT(glm::dot(n, c - box), 0.f) << "box polygon " << p;
    } else {
      EXPECT_GT(glm::dot(n, room_centre - c), 0.f) << "room polygon " << p;
    }
    if (s.MaterialOf(p).IsEmitter()) {
      ++emitters;
      EXPECT_NEAR(n.y, -1.f, 1e-6f);
      EXPECT_NEAR(s.MaterialOf(p).emission.x, 3.14159265f * 17.f, 1e-3f);
    }
  }
  EXPECT_GE(emitters, 1);
}

// ---- Furnace -----------------------------------------------------------------

TEST(FurnaceTest, ClosedInwardUnitCube) {
  for (uint32_t n : {1u, 4u}) {
    Scene s = MakeFurnace(0.5f, 2.f, n);
    ExpectValidUnrepaired(s, "furnace");
    EXPECT_EQ(s.polygon_count(), 6u * n * n);
    EXPECT_TRUE(IsClosedByIndex(s)) << n;
    double area = 0;
    for (size_t p = 0; p < s.polygon_count(); ++p) {
      area += AreaOf(s, p);
      EXPECT_GT(glm::dot(NormalOf(s, p), glm::vec3(0.5f) - CentroidOf(s, p)), 0.f);
      EXPECT_EQ(s.MaterialOf(p).emission, glm::vec3(2.f));
      EXPECT_EQ(s.MaterialOf(p).reflectance, glm::vec3(0.5f));
    }
    EXPECT_NEAR(area, 6.0, 1e-5);
    ASSERT_EQ(s.cameras.size(), 1u);
    EXPECT_EQ(s.cameras[0].eye, glm::vec3(0.5f));
  }
  EXPECT_EQ(MakeFurnace(0.3f).polygon_count(), 6u);
}

// ---- Halls -------------------------------------------------------------------

uint64_t Fnv(uint64_t h, const void* data, size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001B3ull;
  return h;
}

// Counts, hashes and (optionally) checks each chunk as it streams by; keeps none.
class CheckingSink final : public SceneSink {
 public:
  explicit CheckingSink(bool check) : check_(check) {}
  Status AddChunk(const std::string& name, const Scene& chunk) override {
    ++chunks;
    polygons += chunk.polygon_count();
    max_chunk_bytes = std::max(max_chunk_bytes, chunk.positions.size() * sizeof(glm::vec3) +
                                                    chunk.polygons.size() * sizeof(PolygonIndices) +
                                                    chunk.polygon_material.size() * sizeof(uint32_t));
    hash = Fnv(hash, name.data(), name.size());
    hash = Fnv(hash, chunk.positions.data(), chunk.positions.size() * sizeof(glm::vec3));
    hash = Fnv(hash, chunk.polygons.data(), chunk.polygons.size() * sizeof(PolygonIndices));
    hash = Fnv(hash, chunk.polygon_material.data(), chunk.polygon_material.size() * sizeof(uint32_t));
    size_t emitters = 0;
    for (size_t p = 0; p < chunk.polygon_count(); ++p) emitters += chunk.MaterialOf(p).IsEmitter();
    lights_per_room = emitters;  // the same in every room of a preset
    if (check_) Check(name, chunk);
    return Status::Ok();
  }
  Status AddCamera(const Camera& camera) override {
    cameras.push_back(camera);
    return Status::Ok();
  }

  uint64_t polygons = 0, hash = 0xcbf29ce484222325ull;
  size_t chunks = 0, max_chunk_bytes = 0, lights_per_room = 0, doors_seen = 0;
  std::vector<Camera> cameras;

 private:
  void Check(const std::string& name, const Scene& chunk) {
    ExpectValidFurnished(chunk, name);
    unsigned ix = 0, iz = 0;
    ASSERT_EQ(std::sscanf(name.c_str(), "room_%u_%u", &ix, &iz), 2) << name;
    const float x0 = static_cast<float>(ix) * kHallRoomPitch, z0 = static_cast<float>(iz) * kHallRoomPitch;
    const float eps = 1e-4f;
    const glm::vec3 cell_lo(x0 - eps, -eps, z0 - eps);
    const glm::vec3 cell_hi(x0 + kHallRoomPitch + eps, kHallRoomHeight + eps, z0 + kHallRoomPitch + eps);
    const glm::vec3 in_lo(x0 + eps, -eps, z0 + eps);  // inside the interior, off the walls
    const glm::vec3 in_hi(x0 + kHallRoomSize - eps, kHallRoomHeight + eps, z0 + kHallRoomSize - eps);
    const glm::vec3 room_centre(x0 + 0.5f * kHallRoomSize, 1.5f, z0 + 0.5f * kHallRoomSize);
    // The room's doors, found from the wall pieces above them (on the room's
    // side of the wall, bottom edge at the door's height): the space in front
    // of each, up to 0.6 m into the room and ~0.3 m to either side, stays free.
    struct Keepout {
      glm::vec3 lo, hi;
    };
    std::vector<Keepout> doors;
    for (size_t p = 0; p < chunk.polygon_count(); ++p) {
      if (chunk.MaterialOf(p).name != "wall") continue;
      glm::vec3 lo(INFINITY), hi(-INFINITY);
      for (const glm::vec3& v : Corners(chunk, p)) lo = glm::min(lo, v), hi = glm::max(hi, v);
      if (lo.y < 2.f || hi.y < kHallRoomHeight - eps) continue;  // not a piece above a door
      const glm::vec3 n = NormalOf(chunk, p);
      glm::vec3 klo = lo, khi = hi;
      klo.y = 0.f, khi.y = lo.y;
      for (int a : {0, 2}) {
        if (std::abs(n[a]) > 0.5f) {  // the wall's normal axis: extend into the room
          (n[a] > 0 ? khi[a] : klo[a]) += n[a] > 0 ? 0.6f : -0.6f;
        } else {
          klo[a] -= 0.29f, khi[a] += 0.29f;  // the generator keeps 0.3 m
        }
      }
      doors.push_back({klo, khi});
    }
    doors_seen += doors.size();
    for (size_t p = 0; p < chunk.polygon_count(); ++p) {
      const std::string& m = chunk.MaterialOf(p).name;
      const bool shell = m == "wall" || m == "floor" || m == "ceiling";
      for (const Keepout& k : doors) {
        if (shell) break;
        for (const glm::vec3& v : Corners(chunk, p)) {
          ASSERT_FALSE(glm::all(glm::greaterThan(v, k.lo)) && glm::all(glm::lessThan(v, k.hi)))
              << name << " polygon " << p << " (" << m << ") stands in front of a door";
        }
      }
      const glm::vec3 n = NormalOf(chunk, p), c = CentroidOf(chunk, p);
      for (const glm::vec3& v : Corners(chunk, p)) {
        ASSERT_TRUE(glm::all(glm::greaterThanEqual(v, cell_lo)) && glm::all(glm::lessThanEqual(v, cell_hi)))
            << name << " polygon " << p << " leaves its cell";
        if (!shell) {  // furniture and lights stand inside the room, off its walls
          ASSERT_TRUE(glm::all(glm::greaterThanEqual(v, in_lo)) && glm::all(glm::lessThanEqual(v, in_hi)))
              << name << " polygon " << p << " (" << m << ") touches or crosses a wall";
        }
      }
      // The room's own faces look into it.
      const bool on_interior_face = std::abs(c.x - x0) < eps || std::abs(c.x - x0 - kHallRoomSize) < eps ||
                                    std::abs(c.z - z0) < eps || std::abs(c.z - z0 - kHallRoomSize) < eps;
      if (m == "wall" && on_interior_face) {
        EXPECT_GT(glm::dot(n, room_centre - c), 0.f) << name << " " << p;
      }
      if (m == "floor") {
        EXPECT_NEAR(n.y, 1.f, 1e-6f) << name << " " << p;
      }
      if (m == "ceiling" || m == "light") {
        EXPECT_NEAR(n.y, -1.f, 1e-6f) << name << " " << p;
      }
      if (m == "light") {
        EXPECT_GT(c.y, kHallRoomHeight - 0.1f);
      }
    }
  }
  bool check_;
};

struct HallRun {
  CheckingSink sink;
  double seconds;
};

HallRun Generate(HallPreset preset, bool check, uint64_t seed = 1) {
  HallParams params;
  params.preset = preset;
  params.seed = seed;
  HallRun run{CheckingSink(check), 0.0};
  const auto t0 = std::chrono::steady_clock::now();
  Status st = GenerateHall(params, run.sink);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(st.ok()) << st.message();
  return run;
}

TEST(HallTest, PresetNames) {
  EXPECT_EQ(*ParseHallPreset("sh"), HallPreset::kSH);
  EXPECT_EQ(*ParseHallPreset("MH"), HallPreset::kMH);
  EXPECT_EQ(*ParseHallPreset("Ch"), HallPreset::kCH);
  EXPECT_EQ(*ParseHallPreset("xl"), HallPreset::kXL);
  EXPECT_EQ(*ParseHallPreset("XXL"), HallPreset::kXXL);
  EXPECT_FALSE(ParseHallPreset("huge").ok());
  // The paper's Table 1.
  EXPECT_EQ(HallTargetPolygons(HallPreset::kSH), 65'000u);
  EXPECT_EQ(HallTargetPolygons(HallPreset::kMH), 169'000u);
  EXPECT_EQ(HallTargetPolygons(HallPreset::kCH), 676'000u);
  EXPECT_EQ(HallTargetPolygons(HallPreset::kXL), 5'000'000u);
  EXPECT_EQ(HallTargetPolygons(HallPreset::kXXL), 20'000'000u);
}

TEST(HallTest, PaperPresetsHitTheirCountsAndEveryRoomChecksOut) {
  for (HallPreset p : {HallPreset::kSH, HallPreset::kMH, HallPreset::kCH}) {
    HallRun run = Generate(p, /*check=*/true);
    const double target = static_cast<double>(HallTargetPolygons(p));
    const double n = static_cast<double>(run.sink.polygons);
    std::printf("hall preset %d: %llu polygons in %zu rooms (%.2f%% off target), %.3f s with checks\n",
                static_cast<int>(p), static_cast<unsigned long long>(run.sink.polygons), run.sink.chunks,
                100.0 * (n - target) / target, run.seconds);
    EXPECT_NEAR(n, target, 0.02 * target);
    EXPECT_GT(run.sink.doors_seen, 0u);
    ASSERT_EQ(run.sink.cameras.size(), 1u);
    EXPECT_GT(run.sink.chunks, 1u);
    EXPECT_LT(run.sink.max_chunk_bytes, size_t{1} << 20);
  }
}

TEST(HallTest, CameraStandsInTheFirstRoomAtEyeHeight) {
  CheckingSink sink(false);
  HallParams params;
  params.rooms_x = params.rooms_z = 2;
  ASSERT_TRUE(GenerateHall(params, sink).ok());
  ASSERT_EQ(sink.cameras.size(), 1u);
  const Camera& c = sink.cameras[0];
  EXPECT_GT(c.eye.x, 0.5f);
  EXPECT_LT(c.eye.x, kHallRoomSize - 0.5f);
  EXPECT_GT(c.eye.z, 0.4f);
  EXPECT_NEAR(c.eye.y, 1.6f, 0.2f);
  EXPECT_GT(glm::length(c.target - c.eye), 3.f);
  EXPECT_EQ(sink.chunks, 4u);
}

TEST(HallTest, SameSeedSameBytesOtherSeedOtherBytes) {
  const uint64_t a = Generate(HallPreset::kSH, false, 7).sink.hash;
  const uint64_t b = Generate(HallPreset::kSH, false, 7).sink.hash;
  const uint64_t c = Generate(HallPreset::kSH, false, 8).sink.hash;
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(HallTest, ComplexHallHasFewerLightsPerRoom) {
  const size_t sh = Generate(HallPreset::kSH, false).sink.lights_per_room;
  const size_t mh = Generate(HallPreset::kMH, false).sink.lights_per_room;
  const size_t ch = Generate(HallPreset::kCH, false).sink.lights_per_room;
  EXPECT_GT(ch, 0u);
  EXPECT_LT(ch, mh);
  EXPECT_LT(ch, sh);
}

TEST(HallTest, LargeHallStreamsSmallChunks) {
  HallRun run = Generate(HallPreset::kXL, false);
  const double target = static_cast<double>(HallTargetPolygons(HallPreset::kXL));
  std::printf("XL: %llu polygons in %zu rooms, largest chunk %zu bytes, %.3f s\n",
              static_cast<unsigned long long>(run.sink.polygons), run.sink.chunks, run.sink.max_chunk_bytes,
              run.seconds);
  EXPECT_NEAR(static_cast<double>(run.sink.polygons), target, 0.02 * target);
  EXPECT_LT(run.sink.max_chunk_bytes, size_t{1} << 20);
}

// Slow (tens of seconds under sanitizers): set HRAD_SLOW_TESTS=1 to run.
TEST(HallTest, HugeHallCount) {
  if (!std::getenv("HRAD_SLOW_TESTS")) GTEST_SKIP() << "set HRAD_SLOW_TESTS=1";
  HallRun run = Generate(HallPreset::kXXL, false);
  const double target = static_cast<double>(HallTargetPolygons(HallPreset::kXXL));
  std::printf("XXL: %llu polygons in %zu rooms, largest chunk %zu bytes, %.3f s\n",
              static_cast<unsigned long long>(run.sink.polygons), run.sink.chunks, run.sink.max_chunk_bytes,
              run.seconds);
  EXPECT_NEAR(static_cast<double>(run.sink.polygons), target, 0.02 * target);
  EXPECT_LT(run.sink.max_chunk_bytes, size_t{1} << 20);
}

TEST(HallTest, CollectedSmallHallValidates) {
  SceneCollector collector;
  HallParams params;
  params.preset = HallPreset::kMH;
  params.rooms_x = 3;
  params.rooms_z = 2;
  ASSERT_TRUE(GenerateHall(params, collector).ok());
  Scene s = collector.Take();
  EXPECT_EQ(s.materials.size(), 8u);  // the palette, merged across rooms
  ExpectValidFurnished(s, "hall 3x2");
}

TEST(HallTest, HalfGivenRoomGridIsRejected) {
  CheckingSink sink(false);
  HallParams params;
  params.rooms_x = 3;
  EXPECT_FALSE(GenerateHall(params, sink).ok());
}

// ---- Hard cases --------------------------------------------------------------

TEST(HardCaseTest, EachValidatesWithOneEmitterAndACamera) {
  for (const char* name :
       {"shared-edge", "tiny-light", "coplanar-overlap", "piercing", "bright-room", "two-sided", "two-rooms"}) {
    Expected<HardCase> which = ParseHardCase(name);
    ASSERT_TRUE(which.ok()) << name;
    Scene s = MakeHardCase(*which);
    if (std::string(name) == "coplanar-overlap") {  // by design: ValidateScene cuts the floor around the square
      Scene copy = s;
      ValidationReport rep;
      ASSERT_TRUE(ValidateScene(copy, name, &rep).ok());
      EXPECT_EQ(rep.cut_coplanar_overlaps, 1u);
    } else if (std::string(name) == "piercing") {  // by design: the floor, the shelf and the wall's two faces are cut
      ExpectValidUnrepaired(s, name, 4);
    } else if (std::string(name) == "two-sided") {  // the Cornell box's ceiling, cut around its light
      ExpectValidUnrepaired(s, name, 0, 1);
    } else {
      ExpectValidUnrepaired(s, name);
    }
    EXPECT_EQ(s.cameras.size(), 1u) << name;
    size_t emitters = 0;
    for (size_t p = 0; p < s.polygon_count(); ++p)
      if (s.MaterialOf(p).IsEmitter()) {
        ++emitters;
        EXPECT_NEAR(NormalOf(s, p).y, -1.f, 1e-6f) << name;  // lights face down onto the scene
      }
    EXPECT_EQ(emitters, 1u) << name;
  }
  EXPECT_FALSE(ParseHardCase("nope").ok());
}

TEST(HardCaseTest, TwoRoomsFaceInwardAndMeetOnlyAtTheDoor) {
  const Scene s = MakeTwoRooms();
  EXPECT_EQ(s.polygon_count(), 24u);
  // Just in front of every polygon lies the inside of room A, room B or
  // the door's passage between them.
  auto inside = [](glm::vec3 p) {
    const bool height = p.y > 0.f && p.y < 2.5f, depth = p.z > 0.f && p.z < 3.f;
    const bool a = p.x > 0.f && p.x < 3.f, b = p.x > 3.1f && p.x < 6.1f;
    const bool door = p.x >= 3.f && p.x <= 3.1f && p.z > 1.05f && p.z < 1.95f && p.y > 0.f && p.y < 2.f;
    return (height && depth && (a || b)) || door;
  };
  double area_a = 0.0, area_b = 0.0;
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const std::array<glm::vec3, 4> c = s.Corners(p);
    const glm::vec3 centre = geometry::Centroid(c);
    EXPECT_TRUE(inside(centre + 1e-3f * NormalOf(s, p))) << "polygon " << p << " faces out";
    const double a = geometry::Area(c);
    (centre.x < 3.07f ? area_a : area_b) += a;  // the passage (centres at x = 3.05) with room A
  }
  // Each room: floor 9, ceiling 9, four walls of 7.5 (less the door's 1.8
  // on the shared one); the passage's 0.09 + 0.4 + 0.09 in room A's half.
  EXPECT_NEAR(area_a, 18.0 + 30.0 - 1.8 + 0.09 + 0.2 + 0.2 + 0.09, 1e-4);
  EXPECT_NEAR(area_b, 18.0 + 30.0 - 1.8, 1e-4);
}

TEST(HardCaseTest, TinyLightIsOneSquareCentimetreOfAMegawattPerSquareMetre) {
  Scene s = MakeHardCase(HardCase::kTinyBrightLight);
  for (size_t p = 0; p < s.polygon_count(); ++p)
    if (s.MaterialOf(p).IsEmitter()) {
      EXPECT_NEAR(AreaOf(s, p), 1e-4, 1e-9);
      EXPECT_EQ(s.MaterialOf(p).emission.x, 1e6f);
    }
}

TEST(HardCaseTest, SharedEdgeReallySharesAnEdge) {
  Scene s = MakeHardCase(HardCase::kSharedEdge);
  // Floor and wall: corners (0,0,0) and (1,0,0) are in both.
  int both = 0;
  for (glm::vec3 v : {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0)}) {
    int in = 0;
    for (size_t p = 0; p < 2; ++p)
      for (const auto& c : Corners(s, p)) in += c == v;
    both += in == 2;
  }
  EXPECT_EQ(both, 2);
  EXPECT_NEAR(glm::dot(NormalOf(s, 0), NormalOf(s, 1)), 0.f, 1e-6f);  // at a right angle
}

}  // namespace
}  // namespace hrad
