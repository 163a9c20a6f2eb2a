// The MGF reader: every entity, composed transforms and arrays, includes,
// colours, the Cornell box against `hrad generate cornell`, and malformed
// files, each with its error naming the file and line.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hrad/scene_io.h"
#include "scene/mgf_color.h"
#include "scene/procedural.h"

namespace hrad {
namespace {

constexpr double kPi = std::numbers::pi;

class MgfTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() / ("hrad_mgf_" + std::string(info->name()) + "_" +
                                                     std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::filesystem::path p = dir_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
  Scene Load(const std::string& name, const std::string& text, LoadOptions options = {},
             LoadReport* report = nullptr) {
    auto scene = LoadScene(Write(name, text), options, report);
    EXPECT_TRUE(scene.ok()) << scene.status().message();
    return scene.ok() ? std::move(*scene) : Scene{};
  }
  // The error of loading `text`; checks it names the file and `line`.
  std::string Error(const std::string& text, int line, const std::string& name = "bad.mgf") {
    const std::string path = Write(name, text);
    auto scene = LoadScene(path);
    EXPECT_FALSE(scene.ok());
    if (scene.ok()) return {};
    const std::string& m = scene.status().message();
    EXPECT_NE(m.find(name + ":" + std::to_string(line) + ":"), std::string::npos) << m;
    return m;
  }

  std::filesystem::path dir_;
};

double Area(const Scene& s, size_t p) {
  const auto c = s.Corners(p);
  return static_cast<double>(geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(s.VertexCount(p)))));
}
double TotalArea(const Scene& s) {
  double a = 0.0;
  for (size_t p = 0; p < s.polygon_count(); ++p) a += Area(s, p);
  return a;
}
// Every polygon's normal points away from `centre` (a closed convex shape around it).
bool FacesOutward(const Scene& s, glm::vec3 centre) {
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const auto c = s.Corners(p);
    const std::span<const glm::vec3> poly(c.data(), static_cast<size_t>(s.VertexCount(p)));
    if (!(glm::dot(geometry::Normal(poly), geometry::Centroid(poly) - centre) > 0.f)) return false;
  }
  return true;
}

LoadOptions OneSided() {
  LoadOptions o;
  o.mgf_one_sided = true;
  return o;
}

const char* kSquare = R"(v a =
	p 0 0 0
v b =
	p 1 0 0
v c =
	p 1 1 0
v d =
	p 0 1 0
)";

TEST_F(MgfTest, FaceAndMaterialWithColourAndContinuation) {
  const Scene s = Load("face.mgf", std::string(kSquare) + R"(# a grey face, then a red one
m grey =
	c
		cxy 0.333333 0.333333
	rd 0.5
	sides 1
f a b \
  c d
m red =
	c
		cxy 0.556142 0.338226
	rd 0.208783
	sides 1
f d c b a
)");
  ASSERT_EQ(s.polygon_count(), 2u);
  EXPECT_TRUE(s.IsQuad(0));
  EXPECT_NEAR(Area(s, 0), 1.0, 1e-6);
  const Material& grey = s.MaterialOf(0);
  EXPECT_EQ(grey.name, "grey");
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(grey.reflectance[c], 0.5f, 1e-4f);
  const Material& red = s.MaterialOf(1);  // hrad generate cornell's red, 0.63 0.065 0.05
  EXPECT_NEAR(red.reflectance.x, 0.63f, 2e-3f);
  EXPECT_NEAR(red.reflectance.y, 0.065f, 2e-3f);
  EXPECT_NEAR(red.reflectance.z, 0.05f, 2e-3f);
  const glm::vec3 n0 = geometry::Normal(std::span<const glm::vec3>(s.Corners(0).data(), 4));
  const glm::vec3 n1 = geometry::Normal(std::span<const glm::vec3>(s.Corners(1).data(), 4));
  EXPECT_NEAR(n0.z, 1.f, 1e-6f);  // counter-clockwise seen from +z
  EXPECT_NEAR(n1.z, -1.f, 1e-6f);
}

TEST_F(MgfTest, TwoSidedByDefaultAsMgfSays) {
  // No `sides`: MGF's default is two-sided, read as two back-to-back polygons.
  const std::string text = std::string(kSquare) + "m w =\n rd .5\nf a b c d\n";
  const Scene two = Load("two.mgf", text);
  ASSERT_EQ(two.polygon_count(), 2u);
  const glm::vec3 n0 = geometry::Normal(std::span<const glm::vec3>(two.Corners(0).data(), 4));
  const glm::vec3 n1 = geometry::Normal(std::span<const glm::vec3>(two.Corners(1).data(), 4));
  EXPECT_NEAR(n0.z, 1.f, 1e-6f);
  EXPECT_NEAR(n1.z, -1.f, 1e-6f);
  LoadOptions one;
  one.mgf_one_sided = true;
  EXPECT_EQ(Load("one.mgf", text, one).polygon_count(), 1u);
  EXPECT_EQ(Load("s1.mgf", std::string(kSquare) + "m w =\n rd .5\n sides 1\nf a b c d\n").polygon_count(), 1u);
  EXPECT_NE(Error(std::string(kSquare) + "m w =\n sides 3\n", 10).find("sides must be 1 or 2"), std::string::npos);
}

TEST_F(MgfTest, ConcaveFaceIsCoveredExactly) {
  // An L of area 3, concave at (1, 1).
  const Scene s = Load("l.mgf", R"(m w =
	rd 0.5
	sides 1
v p0 =
	p 0 0 0
v p1 =
	p 2 0 0
v p2 =
	p 2 1 0
v p3 =
	p 1 1 0
v p4 =
	p 1 2 0
v p5 =
	p 0 2 0
f p0 p1 p2 p3 p4 p5
)");
  ASSERT_GE(s.polygon_count(), 4u);
  EXPECT_NEAR(TotalArea(s), 3.0, 1e-5);
  for (size_t p = 0; p < s.polygon_count(); ++p) {
    const auto c = s.Corners(p);
    const std::span<const glm::vec3> poly(c.data(), static_cast<size_t>(s.VertexCount(p)));
    EXPECT_NEAR(geometry::Normal(poly).z, 1.f, 1e-6f) << p;
    const glm::vec3 m = geometry::Centroid(poly);
    EXPECT_FALSE(m.x > 1.f && m.y > 1.f) << "a piece outside the L";
  }
}

TEST_F(MgfTest, PrimitivesHaveTheirAreaAndFaceOutward) {
  LoadOptions fine;
  fine.mgf_segments = 64;
  struct Case {
    const char* body;
    double area;
    glm::vec3 centre;
    double tolerance;
  };
  const double r = 0.5;
  const Case cases[] = {
      {"v c =\n p 1 2 3\nsph c 0.5\n", 4 * kPi * r * r, {1, 2, 3}, 0.005},
      {"v a =\n p 0 0 0\nv b =\n p 0 0 2\ncyl a 0.5 b\n", 2 * kPi * r * 2, {0, 0, 1}, 0.005},
      {"v a =\n p 0 0 0\nv b =\n p 0 0 1\ncone a 0.5 b 0\n", kPi * r * std::sqrt(r * r + 1), {0, 0, 0.3f}, 0.005},
      {"v c =\n p 0 0 0\n n 0 0 1\ntorus c 0.5 1.5\n", 4 * kPi * kPi * 1.0 * 0.5, {0, 0, 0}, 0.005},
      {"v a =\n p 0 0 0\nv b =\n p 1 0 0\nv c =\n p 1 1 0\nv d =\n p 0 1 0\nprism a b c d 2\n", 2 + 4 * 2,
       {0.5f, 0.5f, 1}, 1e-6},
  };
  for (const Case& c : cases) {
    const Scene s = Load("prim.mgf", std::string("m w =\n rd 0.5\n sides 1\n") + c.body, fine);
    EXPECT_NEAR(TotalArea(s) / c.area, 1.0, c.tolerance) << c.body;
    if (std::string(c.body).find("torus") == std::string::npos) {
      EXPECT_TRUE(FacesOutward(s, c.centre)) << c.body;
      continue;
    }
    // The torus (axis z, major radius 1): away from the tube's centre line.
    for (size_t p = 0; p < s.polygon_count(); ++p) {
      const auto q = s.Corners(p);
      const std::span<const glm::vec3> poly(q.data(), static_cast<size_t>(s.VertexCount(p)));
      const glm::vec3 m = geometry::Centroid(poly);
      const glm::vec3 on_circle = glm::normalize(glm::vec3(m.x, m.y, 0.f));
      EXPECT_GT(glm::dot(geometry::Normal(poly), m - on_circle), 0.f) << p;
    }
  }
  // Negative radius: the same sphere, facing in.
  const Scene in = Load("in.mgf", "m w =\n rd 0.5\n sides 1\nv c =\n p 0 0 0\nsph c -1\n");
  EXPECT_FALSE(FacesOutward(in, {0, 0, 0}));
  // A ring (annulus) facing its vertex's normal.
  const Scene ring = Load("ring.mgf", "m w =\n rd 0.5\n sides 1\nv c =\n p 0 0 0\n n 0 -1 0\nring c 1 2\n", fine);
  EXPECT_NEAR(TotalArea(ring) / (kPi * 3.0), 1.0, 0.005);
  for (size_t p = 0; p < ring.polygon_count(); ++p)
    EXPECT_NEAR(geometry::Normal(std::span<const glm::vec3>(ring.Corners(p).data(), static_cast<size_t>(ring.VertexCount(p)))).y,
                -1.f, 1e-5f);
  // Tessellation control: more segments, more polygons.
  LoadOptions coarse;
  coarse.mgf_segments = 8;
  const Scene few = Load("few.mgf", "m w =\n rd 0.5\n sides 1\nv c =\n p 0 0 0\nsph c 1\n", coarse);
  const Scene many = Load("many.mgf", "m w =\n rd 0.5\n sides 1\nv c =\n p 0 0 0\nsph c 1\n", fine);
  EXPECT_EQ(few.polygon_count(), 8u * 4u);
  EXPECT_EQ(many.polygon_count(), 64u * 32u);
}

// Found with tests/fuzz/fuzz_mgf (hand-made inputs run through it, not the
// fuzzer's mutations): `xf -i N` expanded its ops N times (N up to
// 10^9) and array instance k applied its ops k times (quadratic in the
// count), so a one-line xf hung or ran out of memory; nested arrays were
// each held to 10^6 instances but not their product.
TEST_F(MgfTest, HugeRepeatsAndArraysCostLittleAndNestedArraysAreHeldTo1e6) {
  // 360,000,000 turns of 1 degree: the identity, in log N products.
  const Scene turned = Load("i.mgf", std::string(kSquare) + "m w =\n rd .5\n sides 1\nxf -i 360000000 -rz 1\nf a b c d\nxf\n");
  ASSERT_EQ(turned.polygon_count(), 1u);
  EXPECT_NEAR(turned.Corners(0)[1].x, 1.f, 1e-3f);
  EXPECT_NEAR(turned.Corners(0)[1].y, 0.f, 1e-3f);
  // 10^5 instances of nothing, then a face: each instance one product (not
  // 5 * 10^9 in all).
  const Scene many = Load("a.mgf", std::string(kSquare) + "m w =\n rd .5\n sides 1\nxf -a 100000 -t 1 0 0\nxf\nf a b c d\n");
  EXPECT_EQ(many.polygon_count(), 1u);
  // 1,000 x 1,001 nested instances: refused before the first is made.
  const std::string nested = Error(std::string(kSquare) + "m w =\n rd .5\n sides 1\nxf -a 1000 -t 2 0 0\nxf -a 1001 -t 0 2 0\n"
                                                          "f a b c d\nxf\nxf\n",
                                   13);
  EXPECT_NE(nested.find("more than 10^6 instances"), std::string::npos) << nested;
  // LoadOptions::max_polygons: a scene of more polygons is refused, naming the file.
  LoadOptions capped;
  capped.max_polygons = 99;
  const std::string path = Write("cap.mgf", std::string(kSquare) + "m w =\n rd .5\n sides 1\nxf -a 100 -t 2 0 0\nf a b c d\nxf\n");
  auto refused = LoadScene(path, capped);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find(path), std::string::npos) << refused.status().message();
  EXPECT_NE(refused.status().message().find("more than 99 polygons"), std::string::npos) << refused.status().message();
  capped.max_polygons = 100;
  EXPECT_TRUE(LoadScene(path, capped).ok());
}

// Found by fuzz_mgf: 1,000 x 582 instances of a block whose faces make no
// polygons took minutes; LoadOptions::mgf_max_entities bounds that work.
TEST_F(MgfTest, MaxEntitiesCountsEveryReplay) {
  const std::string path = Write("e.mgf", std::string(kSquare) + "m w =\n rd .5\n sides 1\nxf -a 10 -t 2 0 0\n"
                                                                   "v e =\n p 0 0 0\nf a b c d\nxf\n");
  LoadOptions options;
  options.mgf_max_entities = 8 + 3 + 1 + 10 * 3;  // kSquare, m, the xf, 10 x its block
  EXPECT_TRUE(LoadScene(path, options).ok());
  options.mgf_max_entities -= 1;
  auto refused = LoadScene(path, options);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find(path), std::string::npos) << refused.status().message();
  EXPECT_NE(refused.status().message().find("more than 41 entities"), std::string::npos) << refused.status().message();
}

TEST_F(MgfTest, TransformsComposeInOrderAndArraysRepeat) {
  // Inner translate then rotate 90 about z, outer scale 2: b = (1, 0, 0) ->
  // (2, 0, 0) -> (0, 2, 0) -> (0, 4, 0); a = (0, 0, 0) -> (0, 2, 0).
  const Scene s = Load("xf.mgf", std::string(kSquare) + R"(m w =
	rd 0.5
	sides 1
xf -s 2
	xf -t 1 0 0 -rz 90
		f a b c d
	xf
xf
)");
  ASSERT_EQ(s.polygon_count(), 1u);
  const auto c = s.Corners(0);
  EXPECT_NEAR(c[0].x, 0.f, 1e-5f);
  EXPECT_NEAR(c[0].y, 2.f, 1e-5f);  // a
  EXPECT_NEAR(c[1].x, 0.f, 1e-5f);
  EXPECT_NEAR(c[1].y, 4.f, 1e-5f);  // b
  EXPECT_NEAR(Area(s, 0), 4.0, 1e-5);
  // Arrays: -a 3 -t 5 0 0 gives x offsets 0, 5, 10; two dimensions multiply;
  // -i 2 repeats what follows it.
  const Scene arr = Load("arr.mgf", std::string(kSquare) + "m w =\n rd .5\n sides 1\nxf -a 3 -t 5 0 0 -a 2 -t 0 0 7\nf a b c d\nxf\n"
                                                          "xf -i 2 -t 0 0 100\nf a b c d\nxf\n");
  ASSERT_EQ(arr.polygon_count(), 7u);
  std::map<std::pair<int, int>, int> where;
  for (size_t p = 0; p < 6; ++p) ++where[{static_cast<int>(std::lround(arr.Corners(p)[0].x)),
                                         static_cast<int>(std::lround(arr.Corners(p)[0].z))}];
  for (int x : {0, 5, 10})
    for (int z : {0, 7}) EXPECT_EQ((where[{x, z}]), 1) << x << " " << z;
  EXPECT_NEAR(arr.Corners(6)[0].z, 200.f, 1e-4f);
  // A mirror keeps a closed shape facing out.
  const Scene mirrored = Load("mir.mgf", "m w =\n rd .5\n sides 1\nv c =\n p 3 0 0\nxf -mx\nsph c 1\nxf\n");
  EXPECT_TRUE(FacesOutward(mirrored, {-3, 0, 0}));
}

TEST_F(MgfTest, IncludesResolveRelativeToTheIncludingFileWithTheirTransform) {
  Write("parts/square.mgf", std::string(kSquare) + "f a b c d\n");
  Write("parts/two.mgf", "i square.mgf\ni square.mgf -t 0 0 3\n");  // relative to parts/
  const Scene s = Load("main.mgf", "m w =\n rd .5\n sides 1\ni parts/two.mgf -s 2\n");
  ASSERT_EQ(s.polygon_count(), 2u);
  EXPECT_NEAR(s.Corners(1)[0].z, 6.f, 1e-5f);
  EXPECT_NEAR(Area(s, 1), 4.0, 1e-5);
}

TEST_F(MgfTest, ColoursFromTemperatureSpectrumAndMixture) {
  // The CIE fit: D65's black-body neighbour and a flat spectrum.
  const glm::dvec2 t6504 = mgf::BlackBodyChromaticity(6504.0);
  EXPECT_NEAR(t6504.x, 0.3135, 0.003);  // Planckian locus at 6504 K
  EXPECT_NEAR(t6504.y, 0.3237, 0.003);
  const glm::dvec2 a = mgf::BlackBodyChromaticity(2856.0);  // illuminant A
  EXPECT_NEAR(a.x, 0.4476, 0.003);
  EXPECT_NEAR(a.y, 0.4074, 0.003);
  glm::dvec2 flat;
  const double samples[] = {1, 1, 1, 1, 1};
  ASSERT_TRUE(mgf::SpectrumChromaticity(380, 780, samples, &flat));
  EXPECT_NEAR(flat.x, 1.0 / 3.0, 0.004);
  EXPECT_NEAR(flat.y, 1.0 / 3.0, 0.004);
  // In a file: a warm cct emitter is redder than blue; a 50/50 mix of two
  // colours lies between them.
  const Scene s = Load("col.mgf", std::string(kSquare) + R"(c warm =
	cct 2856
c blue =
	cspec 380 780 1 0.9 0.6 0.4 0.3
m lamp =
	c warm
	ed 179
m mixed =
	c
		cmix 1 warm 1 blue
	rd 0.3
m lamp
f a b c d
m mixed
f d c b a
)", OneSided());
  ASSERT_EQ(s.polygon_count(), 2u);
  const glm::vec3 e = s.MaterialOf(0).emission;
  EXPECT_GT(e.x, e.z);
  // ed 179 lm/m^2 of white would be 1 W/m^2; a warm colour of that
  // luminance has about that luminance in RGB.
  EXPECT_NEAR(0.2126f * e.x + 0.7152f * e.y + 0.0722f * e.z, 1.f, 0.1f);
  const glm::vec3 m = s.MaterialOf(1).reflectance;
  EXPECT_GT(m.z, 0.f);
  EXPECT_GT(m.x, 0.f);
}

TEST_F(MgfTest, IgnoredAndUnknownEntitiesAreWarningsWithTheirLine) {
  LoadReport report;
  const Scene s = Load("warn.mgf", std::string(kSquare) + "m shiny =\n rd .5\n rs .2 .05\nfrobnicate 1 2\nf a b c d\n",
                       OneSided(), &report);
  EXPECT_EQ(s.polygon_count(), 1u);
  bool rs = false, unknown = false;
  for (const std::string& w : report.warnings) {
    rs |= w.find("warn.mgf:11: 'rs' of material 'shiny' ignored") != std::string::npos;
    unknown |= w.find("warn.mgf:12: unknown entity 'frobnicate'") != std::string::npos;
  }
  EXPECT_TRUE(rs);
  EXPECT_TRUE(unknown);
  // A face whose corners collapse to two points is skipped, and said so.
  LoadReport degenerate;
  const Scene d = Load("deg.mgf", std::string(kSquare) + "m w =\n rd .5\nf a a b b\nf a b c d\n", OneSided(),
                       &degenerate);
  EXPECT_EQ(d.polygon_count(), 1u);
  bool said = false;
  for (const std::string& w : degenerate.warnings) said |= w.find("1 degenerate polygon(s)") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST_F(MgfTest, ReflectanceAboveOneIsRefusedOrClippedAsAsked) {
  const std::string text = std::string(kSquare) + "m hot =\n c\n  cxy 0.6 0.3\n rd 0.9\nf a b c d\n";
  const std::string m = Error(text, 13, "refl.mgf");
  EXPECT_NE(m.find("material 'hot'"), std::string::npos) << m;
  LoadOptions clip = OneSided();
  clip.clip_reflectance = true;
  LoadReport report;
  const Scene s = Load("refl.mgf", text, clip, &report);
  ASSERT_EQ(s.polygon_count(), 1u);
  EXPECT_LT(s.MaterialOf(0).reflectance.x, 1.f);
  bool warned = false;
  for (const std::string& w : report.warnings) warned |= w.find("'hot'") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST_F(MgfTest, CornellBoxMatchesTheBuiltInOne) {
  auto mgf = LoadScene(std::string(HRAD_SOURCE_DIR) + "/tests/scene/data/cornell.mgf");
  ASSERT_TRUE(mgf.ok()) << mgf.status().message();
  Scene built = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(built, "built-in Cornell box").ok());  // as a load leaves it: the ceiling cut around the light
  auto per_material = [](const Scene& s) {
    std::map<std::string, std::pair<double, Material>> out;
    for (size_t p = 0; p < s.polygon_count(); ++p) {
      auto& [area, material] = out[s.MaterialOf(p).name];
      area += Area(s, p);
      material = s.MaterialOf(p);
    }
    return out;
  };
  const auto a = per_material(*mgf), b = per_material(built);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, ref] : b) {
    ASSERT_TRUE(a.contains(name)) << name;
    const auto& [area, material] = a.at(name);
    EXPECT_NEAR(area / ref.first, 1.0, 0.01) << name;
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(material.reflectance[c], ref.second.reflectance[c], 0.01f * ref.second.reflectance[c] + 1e-4f)
          << name << " channel " << c;
      EXPECT_NEAR(material.emission[c], ref.second.emission[c], 0.01f * ref.second.emission[c] + 1e-4f)
          << name << " channel " << c;
    }
  }
}

// Malformed files: one clear error each, with file and line.
// The CIE daylight bases S1 and S2 are negative by definition and are
// meant to be mixed: D65 = S0 + M1 S1 + M2 S2 (CIE 15, 10 nm from 380 to
// 780 nm). cmix weighs each colour by its luminance, so the weights are
// the coefficients times each basis's own luminance. Only the colour that
// a material uses must be physical.
TEST_F(MgfTest, NegativeBasisSpectraMixIntoAPhysicalColour) {
  const std::vector<double> s0 = {63.4,  65.8,  94.8,  104.8, 105.9, 96.8,  113.9, 125.6, 125.5, 121.3, 121.3,
                                  113.5, 113.1, 110.8, 106.5, 108.8, 105.3, 104.4, 100.0, 96.0,  95.1,  89.1,
                                  90.5,  90.3,  88.4,  84.0,  85.1,  81.9,  82.6,  84.9,  81.3,  71.9,  74.3,
                                  76.4,  63.3,  71.7,  77.0,  65.2,  47.7,  68.6,  65.0};
  const std::vector<double> s1 = {38.5, 35.0, 43.4, 46.3,  43.9,  37.1,  36.7,  35.9,  32.6,  27.9,  24.3,
                                  20.1, 16.2, 13.2, 8.6,   6.1,   4.2,   1.9,   0.0,   -1.6,  -3.5,  -3.5,
                                  -5.8, -7.2, -8.6, -9.5,  -10.9, -10.7, -12.0, -14.0, -13.6, -12.0, -13.3,
                                  -12.9, -10.6, -11.6, -12.2, -10.2, -7.8, -11.2, -10.4};
  const std::vector<double> s2 = {3.0,  1.2,  -1.1, -0.5, -0.7, -1.2, -2.6, -2.9, -2.8, -2.6, -2.6, -1.8, -1.5, -1.3,
                                  -1.2, -1.0, -0.5, -0.3, 0.0,  0.2,  0.5,  2.1,  3.2,  4.1,  4.7,  5.1,  6.7,  7.3,
                                  8.6,  9.8,  10.2, 8.3,  9.6,  8.5,  7.0,  7.6,  8.0,  6.7,  5.2,  7.4,  6.8};
  auto spectrum = [](const std::vector<double>& v) {
    std::ostringstream text;
    text << "cspec 380 780";
    for (double x : v) text << ' ' << x;
    text << '\n';
    return text.str();
  };
  auto luminance = [](const std::vector<double>& v) { return mgf::Colour::FromSpectrum(380, 780, v)->xyz.y; };
  // D65: x 0.3127, y 0.3290 (CIE 15's M1 and M2 for that chromaticity).
  const double m1 = -0.2897, m2 = -0.6668;
  const std::string bases = "c S0 =\n" + spectrum(s0) + "c S1 =\n" + spectrum(s1) + "c S2 =\n" + spectrum(s2);
  std::ostringstream d65;
  d65.precision(9);
  d65 << "c d65 =\n cmix " << luminance(s0) << " S0 " << m1 * luminance(s1) << " S1 " << m2 * luminance(s2) << " S2\n";
  const Scene s = Load("d65.mgf", std::string(kSquare) + bases + d65.str() + "m w =\n c d65\n rd 0.5\nf a b c d\n", OneSided());
  ASSERT_EQ(s.polygon_count(), 1u);
  const glm::dvec3 expected = mgf::ChromaticityToRgb({0.3127, 0.3290}, 0.5);
  const glm::vec3 rho = s.MaterialOf(0).reflectance;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(rho[c], expected[c], 0.01 * expected[c]) << c;
  // Not white: D65 is bluer than hrad's equal-energy white.
  EXPECT_GT(rho.z, 1.05f * rho.x);

  // A basis used as it is, or a mix that stays negative, is refused where
  // a material uses it, naming the colour.
  std::string m = Error(std::string(kSquare) + bases + "m w =\n c S1\n rd 0.5\n", 17);
  EXPECT_NE(m.find("'rd' uses colour 'S1', which is not physical: its spectrum is negative at"), std::string::npos) << m;
  m = Error(std::string(kSquare) + bases + "c bad =\n cmix 1 S0 -3 S2\nm w =\n c bad\n ed 10\n", 19);
  EXPECT_NE(m.find("'ed' uses colour 'bad', which is not physical"), std::string::npos) << m;
  // S2's luminance is not zero, but a colour of none cannot be weighed.
  m = Error(std::string(kSquare) + "c dark =\n cspec 380 780 0 0 0\nc mix =\n cmix 1 dark\n", 12);
  EXPECT_NE(m.find("cmix colour 'dark' has no luminance for its weight to scale"), std::string::npos) << m;
}

TEST_F(MgfTest, MalformedFilesGiveOneErrorWithFileAndLine) {
  const std::string sq(kSquare);  // 8 lines
  struct Case {
    std::string text;
    int line;
    std::string says;
  };
  const Case cases[] = {
      {sq + "f a b nowhere\n", 9, "vertex 'nowhere' is not defined"},
      {"v a =\n p 0 1.2.3 0\n", 2, "'1.2.3' is not a number"},
      {"v a =\n p 0 nan 0\n", 2, "is not a number"},
      {sq + "xf -t 1 0 0\nf a b c d\n", 9, "not ended"},
      {sq + "xf\n", 9, "xf end without a transform"},
      {sq + "f a b c d \\\n", 9, "continuation at the end"},
      {sq + "f a b\n", 9, "at least 3 vertices"},
      {"m w =\n rd -0.5\n", 2, "must not be negative"},
      {sq + "ring a 0 1\n", 9, "has no normal"},
      {sq + "xf -q 3\nxf\n", 9, "unknown transform argument '-q'"},
      {sq + "sph a 0\n", 9, "radius is 0"},
      {"p 1 2 3\n", 1, "outside a vertex definition"},
      {sq + "i missing.mgf\n", 9, "cannot open"},
      {"c undefined_colour\n", 1, "undefined colour"},
      {sq + "xf -a 0 -t 1 0 0\nxf\n", 9, "at least 1"},
  };
  for (const Case& c : cases) {
    const std::string m = Error(c.text, c.line);
    EXPECT_NE(m.find(c.says), std::string::npos) << "expected '" << c.says << "' in: " << m;
  }
  // An include loop: the chain of includes down to the one that closes it.
  Write("loop_b.mgf", "i loop_a.mgf\n");
  const std::string m = Error("# a\ni loop_b.mgf\n", 2, "loop_a.mgf");
  EXPECT_NE(m.find("loop_b.mgf:1: include loop"), std::string::npos) << m;
  // An error inside an included file names that file, and the include.
  Write("inner.mgf", "v a =\n p 0 x 0\n");
  const std::string inner = Error("\ni inner.mgf\n", 2, "outer.mgf");
  EXPECT_NE(inner.find("inner.mgf:2:"), std::string::npos) << inner;
}

}  // namespace
}  // namespace hrad
