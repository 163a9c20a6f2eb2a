// End-to-end tests of the `hrad` command line: exit codes, messages, and
// the files it writes, through the real binary.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_fixture.h"

using hrad_cli_test::CliTest;
using hrad_cli_test::ReadFile;
using hrad_cli_test::RunResult;

namespace {

TEST_F(CliTest, VersionAndHelp) {
  RunResult r = Run("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("hrad "), std::string::npos);
  for (const char* sub : {"generate", "generate cornell", "generate hall", "generate furnace", "generate hardcase",
                          "info", "render"}) {
    r = Run(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST_F(CliTest, UsageErrorsExitWithOne) {
  EXPECT_EQ(Run("").exit_code, 1);
  EXPECT_EQ(Run("frobnicate").exit_code, 1);
  EXPECT_EQ(Run("render").exit_code, 1);  // missing scene and output
  RunResult r = Run("generate furnace --reflectance 1.5 -o " + Path("f.glb"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--reflectance must be in [0, 1)"), std::string::npos) << r.err;
  r = Run("generate hall --preset HUGE -o " + Path("h.glb"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("HUGE"), std::string::npos) << r.err;
}

TEST_F(CliTest, MissingSceneNamesTheFile) {
  RunResult r = Run("info " + Path("nothing.glb"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("hrad: error: " + Path("nothing.glb")), std::string::npos) << r.err;
}

TEST_F(CliTest, CornellBoxGeneratesReadsBackAndRenders) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  nlohmann::json info = Info(Path("c.glb"));
  EXPECT_GE(info["input_polygons"].get<int>(), 17);  // 5 walls + light + 2 x 5 box faces, some split
  EXPECT_LE(info["input_polygons"].get<int>(), 34);
  EXPECT_EQ(info["cameras"].get<int>(), 1);
  EXPECT_GE(info["emitter_polygons"].get<int>(), 1);
  EXPECT_NEAR(info["bounds_max"][1].get<double>(), 0.5488, 1e-4);
  // What a solve at the defaults would do with its memory: the box fits.
  EXPECT_EQ(info["memory_plan"], "in core");
  EXPECT_GT(info["memory_limit_bytes"].get<uint64_t>(), 0u);
  EXPECT_GT(info["solve_least_limit_bytes"].get<uint64_t>(), 0u);
  EXPECT_GT(info["solve_in_core_estimate_bytes"].get<uint64_t>(), info["peak_rss_bytes"].get<uint64_t>() / 4);

  RunResult r = Run("render " + Path("c.glb") + " -o " + Path("c.png") + " --width 64 --height 64 --spp 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(std::filesystem::file_size(Path("c.png")), 100u);
  r = Run("render " + Path("c.glb") + " -o " + Path("c.pfm") + " --width 32 --height 16");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::filesystem::file_size(Path("c.pfm")), ReadFile(Path("c.pfm")).find("-1.0\n") + 5 + 32 * 16 * 12);
}

TEST_F(CliTest, RenderWithExplicitCameraAndBadCamera) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  RunResult r = Run("render " + Path("c.glb") + " -o " + Path("c.png") +
                    " --width 16 --height 16 --camera 0.278,0.273,-0.8,0.278,0.273,0,0,1,0,40");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = Run("render " + Path("c.glb") + " -o " + Path("c.png") + " --camera 1,2,3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("expected 10 numbers"), std::string::npos) << r.err;
}

TEST_F(CliTest, SolveRefusesBadOutputsBeforeSolving) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  RunResult r = Run("solve " + Path("c.glb") + " -o " + Path("missing/lit.glb"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing/lit.glb: the folder"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("input polys"), std::string::npos) << "solved before refusing: " << r.err;
  r = Run("solve " + Path("c.glb") + " --image " + Path("view.bmp"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("view.bmp: unknown output format"), std::string::npos) << r.err;
  r = Run("solve " + Path("c.glb") + " --stats " + Path("no/stats.json"));
  EXPECT_EQ(r.exit_code, 1);
}

// The picture of a solution interpolates the lit scene's vertex radiosity:
// hrad render of the lit scene gives the same pixels as solve --image, a
// scene that is not lit renders with its reflectance, and solve --image
// without -o leaves no temporary lit scene behind.
TEST_F(CliTest, RenderShowsALitSceneByItsRadiosity) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  const std::string size = " --width 48 --height 48";
  ASSERT_EQ(Run("-q solve " + Path("c.glb") + " -o " + Path("lit.glb") + " --image " + Path("solve.pfm") + size).exit_code, 0);
  ASSERT_EQ(Run("render " + Path("lit.glb") + " -o " + Path("lit.pfm") + size).exit_code, 0);
  ASSERT_EQ(Run("render " + Path("c.glb") + " -o " + Path("plain.pfm") + size).exit_code, 0);
  EXPECT_EQ(ReadFile(Path("solve.pfm")), ReadFile(Path("lit.pfm")));
  EXPECT_NE(ReadFile(Path("plain.pfm")), ReadFile(Path("lit.pfm")));
  ASSERT_EQ(Run("-q solve " + Path("c.glb") + " --image " + Path("alone.pfm") + size + " --stats " + Path("alone.json"))
                .exit_code,
            0);
  EXPECT_EQ(ReadFile(Path("alone.pfm")), ReadFile(Path("lit.pfm")));
  // Its statistics count the lit scene it wrote for the picture.
  const nlohmann::json alone = nlohmann::json::parse(ReadFile(Path("alone.json")));
  EXPECT_GT(alone.value("output_direct_rays", 0.0), 0.0);
  EXPECT_GE(alone.value("output_s", -1.0), 0.0);
  // A camera refused after the solve leaves no temporary lit scene either.
  EXPECT_EQ(Run("-q solve " + Path("c.glb") + " --image " + Path("bad.pfm") + size + " --camera 0,0,0").exit_code, 1);
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST_F(CliTest, SolveWritesLitSceneImageAndStats) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  RunResult r = Run("solve " + Path("c.glb") + " -o " + Path("lit.glb") + " --stats " + Path("s.json") +
                    " --image " + Path("v.png") + " --width 32 --height 32");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json stats = nlohmann::json::parse(ReadFile(Path("s.json")));
  EXPECT_EQ(stats["input_polygons"].get<int>(), 20);  // 17, the ceiling in four pieces around the light just below it
  EXPECT_GT(stats["links"].get<int>(), 0);
  EXPECT_LT(stats["mem_total_bytes"].get<double>(), stats["peak_rss_bytes"].get<double>());
  EXPECT_GT(std::filesystem::file_size(Path("v.png")), 100u);
  EXPECT_GT(Info(Path("lit.glb"))["input_polygons"].get<int>(), 17);  // the leaves
  // The lit scene's vertices gathered the direct light again (output/direct_light.h), by default only.
  EXPECT_GT(stats["output_direct_rays"].get<double>(), 0.0);
  EXPECT_GE(stats["output_s"].get<double>(), 0.0);
  // The process's peak with the output written: never below the solve's.
  EXPECT_GE(stats["output_peak_rss_bytes"].get<double>(), stats["peak_rss_bytes"].get<double>());
  r = Run("-q solve " + Path("c.glb") + " -o " + Path("mean.glb") + " --stats " + Path("s0.json") + " --direct-rays 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(Path("s0.json")))["output_direct_rays"].get<double>(), 0.0);
  EXPECT_NE(ReadFile(Path("mean.glb")), ReadFile(Path("lit.glb")));
  EXPECT_EQ(Run("solve " + Path("c.glb") + " --direct-rays -1").exit_code, 1);
}

TEST_F(CliTest, QuadMergingCanBeTurnedOff) {
  ASSERT_EQ(Run("generate furnace --reflectance 0.5 -o " + Path("f.glb")).exit_code, 0);
  RunResult r = Run("--no-merge-quads info --json " + Path("f.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["input_polygons"].get<int>(), 12);  // each face as its two triangles
  EXPECT_EQ(info["quads"].get<int>(), 0);
  EXPECT_EQ(Info(Path("f.glb"))["input_polygons"].get<int>(), 6);
}

TEST_F(CliTest, FurnaceAndHardCasesGenerate) {
  ASSERT_EQ(Run("generate furnace --reflectance 0.9 -o " + Path("f.gltf")).exit_code, 0);
  nlohmann::json info = Info(Path("f.gltf"));
  EXPECT_EQ(info["input_polygons"].get<int>(), 6);
  EXPECT_NEAR(info["area_m2"].get<double>(), 6.0, 1e-5);
  EXPECT_NEAR(info["emitted_power_w"][0].get<double>(), 6.0, 1e-5);
  for (const char* name : {"shared-edge", "tiny-light", "coplanar-overlap", "piercing", "bright-room", "two-sided"}) {
    RunResult r = Run(std::string("generate hardcase ") + name + " -o " + Path("h.glb"));
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    EXPECT_GE(Info(Path("h.glb"))["emitter_polygons"].get<int>(), 1) << name;
  }
  EXPECT_EQ(Run("generate hardcase no-such-case -o " + Path("h.glb")).exit_code, 1);
}

// The paper's halls: input polygon counts within 5% after the glTF round trip.
TEST_F(CliTest, HallPresetsHaveThePapersPolygonCounts) {
  for (auto [preset, target] : {std::pair{"SH", 65000.0}, std::pair{"CH", 676000.0}}) {
    RunResult r = Run(std::string("generate hall --preset ") + preset + " -o " + Path("h.glb"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    nlohmann::json info = Info(Path("h.glb"));
    EXPECT_NEAR(info["input_polygons"].get<double>(), target, 0.05 * target) << preset;
    EXPECT_EQ(info["cameras"].get<int>(), 1) << preset;
  }
}

// --rooms: a grid of the preset's rooms, for quick runs at one room's size
// (one SH room: 4,048 polygons; two by three, six times as many and the
// doors between them). Malformed grids are refused naming the option.
TEST_F(CliTest, HallRoomsGivesAGridOfThePresetsRooms) {
  ASSERT_EQ(Run("generate hall --preset SH --rooms 1x1 -o " + Path("one.glb")).exit_code, 0);
  ASSERT_EQ(Run("generate hall --preset SH --rooms 2x3 -o " + Path("six.glb")).exit_code, 0);
  const int one = Info(Path("one.glb"))["input_polygons"].get<int>(), six = Info(Path("six.glb"))["input_polygons"].get<int>();
  EXPECT_GT(one, 1000);
  EXPECT_GT(six, 5 * one);
  EXPECT_LT(six, 7 * one);
  for (const char* bad : {"2", "0x3", "2x", "x2", "2x3x4", "ax3"}) {
    RunResult r = Run(std::string("generate hall --rooms ") + bad + " -o " + Path("bad.glb"));
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_NE(r.err.find("--rooms"), std::string::npos) << r.err;
  }
}

TEST_F(CliTest, SameSeedSameBytes) {
  ASSERT_EQ(Run("generate hall --preset SH --seed 7 -o " + Path("a.glb")).exit_code, 0);
  ASSERT_EQ(Run("generate hall --preset SH --seed 7 -o " + Path("b.glb")).exit_code, 0);
  ASSERT_EQ(Run("generate hall --preset SH --seed 8 -o " + Path("c.glb")).exit_code, 0);
  EXPECT_EQ(ReadFile(Path("a.glb")), ReadFile(Path("b.glb")));
  EXPECT_NE(ReadFile(Path("a.glb")), ReadFile(Path("c.glb")));
}

}  // namespace

// hrad convert: the MGF Cornell box to glTF, read back with the same
// polygons and power; a malformed MGF fails with its line and writes nothing.
TEST_F(CliTest, ConvertMgfToGltf) {
  const std::string mgf = std::string(HRAD_SOURCE_DIR) + "/tests/scene/data/cornell.mgf";
  RunResult r = Run("convert " + mgf + " -o " + Path("c.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json from_mgf = Info(mgf), from_glb = Info(Path("c.glb"));
  EXPECT_EQ(from_glb["input_polygons"], from_mgf["input_polygons"]);
  EXPECT_EQ(from_glb["input_polygons"], 20);  // 17, the ceiling in four pieces around the light just below it
  EXPECT_NEAR(from_glb["area_m2"].get<double>(), from_mgf["area_m2"].get<double>(), 1e-5);
  {
    std::ofstream bad(Path("bad.mgf"));
    bad << "v a =\n p 0 0 zero\n";
  }
  r = Run("convert " + Path("bad.mgf") + " -o " + Path("bad.glb"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.mgf:2: 'zero' is not a number"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(Path("bad.glb")));
}


// hrad reference + hrad compare on the Cornell box: every point lands on the
// lit scene, the error falls as epsilon falls, and the reference's noise is
// reported beside it.
TEST_F(CliTest, ReferenceAndCompare) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  RunResult r = Run("reference " + Path("c.glb") + " -o " + Path("ref.json") + " --points 300 --paths 1024" +
                    " --image " + Path("ref.pfm") + " --width 32 --height 32 --image-spp 16 --image-renders 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(std::filesystem::exists(Path("ref.var.pfm")));
  double previous = 1e9;
  for (const char* epsilon : {"1e-2", "1e-4"}) {
    ASSERT_EQ(Run("-q solve " + Path("c.glb") + " --epsilon " + epsilon + " -o " + Path("lit.glb")).exit_code, 0);
    r = Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["missed_points"], 0);
    EXPECT_GT(j["points"].get<int>(), 250);
    EXPECT_GT(j["reference_noise"].get<double>(), 0.0);
    EXPECT_LT(j["rms_error"].get<double>(), previous) << epsilon;
    previous = j["rms_error"].get<double>();
  }
  // The default lit scene (its vertices' own direct light) against the
  // leaves' means (measured on 20,000 points: p95 0.250 against 0.310).
  ASSERT_EQ(Run("-q solve " + Path("c.glb") + " --epsilon 1e-4 --direct-rays 0 -o " + Path("mean.glb")).exit_code, 0);
  r = Run("compare " + Path("mean.glb") + " " + Path("ref.json") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(previous, nlohmann::json::parse(r.out)["rms_error"].get<double>());
  // And against the lit scene without the near field (the solve's near
  // links gathered again at the vertices; measured on 20,000 points x
  // 4,096 paths at the default epsilon: RMS 0.081 against 0.122).
  ASSERT_EQ(Run("-q solve " + Path("c.glb") + " --epsilon 1e-4 --no-near-field -o " + Path("far.glb")).exit_code, 0);
  r = Run("compare " + Path("far.glb") + " " + Path("ref.json") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(previous, 0.9 * nlohmann::json::parse(r.out)["rms_error"].get<double>());
  // Per patch beside per point: fewer cells than points, and a mean of
  // several points errs less than the points do (the reference's noise
  // averaged: in RMS; the 95th percentile of some 80 patches is their
  // fourth worst, which a crease drawn finer could move either way).
  r = Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --json --patches 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json jp = nlohmann::json::parse(r.out);
  EXPECT_GT(jp["patches"].get<int>(), 17);
  EXPECT_LT(jp["patches"].get<int>(), jp["points"].get<int>());
  EXPECT_LT(jp["patch_rms_error"].get<double>(), jp["rms_error"].get<double>());
  EXPECT_EQ(Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --patches 0").exit_code, 1);
  // --worst: every compared point when asked for more, their shares of the
  // squared error summing to 1, largest first, the largest error among them.
  r = Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --json --worst 100000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json jw = nlohmann::json::parse(r.out);
  ASSERT_EQ(jw["worst"].size(), jw["points"].get<size_t>());
  double shares = 0.0, largest = 0.0, last_share = 2.0;
  for (const auto& w : jw["worst"]) {
    shares += w["share"].get<double>();
    EXPECT_LE(w["share"].get<double>(), last_share);
    last_share = w["share"].get<double>();
    largest = std::max(largest, std::abs(w["error"].get<double>()));
    EXPECT_EQ(w["point"].size(), 3u);
  }
  EXPECT_NEAR(shares, 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(largest, jw["max_error"].get<double>());
  r = Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --worst 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("worst points"), std::string::npos) << r.out;
  // With the images: the solution's render against the reference's.
  ASSERT_EQ(Run("-q solve " + Path("c.glb") + " --epsilon 1e-4 --image " + Path("sol.pfm") +
                " --width 32 --height 32").exit_code, 0);
  r = Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --json --image " + Path("sol.pfm") +
          " --reference-image " + Path("ref.pfm"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json ji = nlohmann::json::parse(r.out);
  EXPECT_GT(ji["image_pixels"].get<int>(), 200);
  EXPECT_NEAR(ji["image_mean_ratio"].get<double>(), 1.0, 0.1);  // same units, same light
  EXPECT_GT(ji["image_noise"].get<double>(), 0.0);
  r = Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --image " + Path("sol.pfm"));
  EXPECT_EQ(r.exit_code, 1);  // --image needs --reference-image
  // A scene that is not lit, and a reference of another scene.
  r = Run("compare " + Path("c.glb") + " " + Path("ref.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("_RADIOSITY"), std::string::npos) << r.err;
  ASSERT_EQ(Run("generate furnace -o " + Path("f.glb")).exit_code, 0);
  ASSERT_EQ(Run("-q solve " + Path("f.glb") + " -o " + Path("flit.glb")).exit_code, 0);
  r = Run("compare " + Path("flit.glb") + " " + Path("ref.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("do not lie on it"), std::string::npos) << r.err;
}

namespace hrad {
namespace {

TEST_F(CliTest, ShootingSolverWithMemoryBudget) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  RunResult r = Run("-q solve " + Path("c.glb") + " --algorithm shoot --memory 200KiB -o " + Path("lit.glb") +
                    " --stats " + Path("s.json") + " --iteration-log " + Path("it.jsonl"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json s = nlohmann::json::parse(ReadFile(Path("s.json")));
  // One line per iteration, rays counted up to the total.
  std::istringstream lines(ReadFile(Path("it.jsonl")));
  std::string line;
  int iterations = 0;
  uint64_t rays = 0;
  while (std::getline(lines, line)) {
    nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_EQ(j["iteration"].get<int>(), ++iterations);
    EXPECT_GE(j["rays"].get<uint64_t>(), rays);
    rays = j["rays"].get<uint64_t>();
    EXPECT_LE(j["resident_bytes"].get<double>(), 1.1 * 204800);
  }
  EXPECT_EQ(iterations, s["iterations"].get<int>());
  EXPECT_EQ(rays, s["rays"].get<uint64_t>());
  EXPECT_EQ(s["mem_budget_bytes"].get<uint64_t>(), 204800u);
  EXPECT_LE(s["mem_resident_peak_bytes"].get<double>(), 1.1 * 204800);
  EXPECT_GT(s["texture_nodes"].get<uint64_t>(), s["input_polygons"].get<uint64_t>());
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_GT(std::filesystem::file_size(Path("lit.glb")), 1000u);
  // The part outside the budget (the visibility structure: Embree's BVH and
  // the scene's buffers it reads in place) is named when it passes a
  // quarter of it: not at 200 KiB (the box's few polygons), but at 4 KB below.
  const uint64_t outside = s["mem_visibility_bytes"].get<uint64_t>() + s["mem_visibility_shared_bytes"].get<uint64_t>();
  EXPECT_GE(s["mem_visibility_shared_bytes"].get<uint64_t>(), 17u * 16u);  // the 17 polygons' indices at least
  ASSERT_LT(4 * outside, 204800u);
  ASSERT_GT(4 * outside, 4000u);
  EXPECT_EQ(r.err.find("note: --memory"), std::string::npos) << r.err;
  // Bad budgets are refused before solving, naming the problem.
  r = Run("solve " + Path("c.glb") + " --algorithm shoot --memory 12XB");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("'12XB': unknown unit"), std::string::npos) << r.err;
  // A budget below the polygons' records is refused; one above them but too
  // small to hold the solve is exceeded, and the solve says so.
  r = Run("solve " + Path("c.glb") + " --algorithm shoot --memory 1KB");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("a memory budget of 1000 bytes is below what this scene takes before any link"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("input polys"), std::string::npos) << "solved before refusing: " << r.err;
  r = Run("solve " + Path("c.glb") + " --algorithm shoot --memory 4KB");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: --memory 3.9 KiB was exceeded"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("note: --memory 3.9 KiB caps everything resident but the visibility structure: Embree's BVH"),
            std::string::npos)
      << r.err;
  r = Run("solve " + Path("c.glb") + " --algorithm shoot --memory 400KB");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("note"), std::string::npos) << r.err;
  // A budget is the shooting solver's: chosen by --memory alone, refused
  // with the standard solver named.
  r = Run("-q solve " + Path("c.glb") + " --memory 400KB --stats " + Path("given.json"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json given = nlohmann::json::parse(ReadFile(Path("given.json")));
  EXPECT_EQ(given["mem_budget_bytes"].get<uint64_t>(), 400000u);
  EXPECT_EQ(given["memory_plan"], "given");
  r = Run("solve " + Path("c.glb") + " --algorithm hrc --memory 1GiB");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--memory needs the shooting solver"), std::string::npos) << r.err;
  r = Run("solve " + Path("c.glb") + " --algorithm shoot --gather gauss-seidel");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no Gauss-Seidel"), std::string::npos) << r.err;
}

// Without --memory (auto) a scene whose in-core solve would not fit the
// memory the process may use is solved out of core under the budget that
// memory leaves, one that fits nowhere is refused before any work, and a
// resume keeps the budget its run chose whatever the limit now.
TEST_F(CliTest, TheDefaultBudgetFollowsTheMemoryTheProcessMayUse) {
  ASSERT_EQ(Run("generate hall --preset SH --rooms 1x1 -o " + Path("room.glb")).exit_code, 0);
  RunResult r = Run("-q solve " + Path("room.glb") + " --memory-limit 64GiB --max-iterations 1 --stats " +
                    Path("in.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json in = nlohmann::json::parse(ReadFile(Path("in.json")));
  EXPECT_EQ(in["memory_plan"], "auto: in core");
  EXPECT_EQ(in["mem_budget_bytes"].get<uint64_t>(), 0u);
  EXPECT_EQ(in["memory_limit_source"], "--memory-limit");
  const uint64_t estimate = in["memory_in_core_estimate_bytes"].get<uint64_t>();
  // The scene's real in-core peak is below its estimate (not under
  // AddressSanitizer, whose shadow and quarantine triple the resident set).
#if !defined(__SANITIZE_ADDRESS__)
  EXPECT_LT(in["peak_rss_bytes"].get<uint64_t>(), estimate);
#endif

  // A limit of the estimate itself: the estimate passes its share.
  const std::string limit = std::to_string(estimate);
  const std::string store = Path("store");
  r = Run("-q solve " + Path("room.glb") + " --memory-limit " + limit + " --max-iterations 2 --store " + store +
          " --stats " + Path("out.json") + " -o " + Path("out.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("note: " + Path("room.glb") + ": "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("solving out of core, --memory"), std::string::npos) << r.err;
  const nlohmann::json out = nlohmann::json::parse(ReadFile(Path("out.json")));
  EXPECT_EQ(out["memory_plan"], "auto: out of core");
  const uint64_t budget = out["mem_budget_bytes"].get<uint64_t>();
  EXPECT_GT(budget, 0u);
  EXPECT_LT(budget, estimate);
#if !defined(__SANITIZE_ADDRESS__)
  EXPECT_LT(out["peak_rss_bytes"].get<uint64_t>(), estimate);
#endif

  // Resumed with another limit (the same scene, --resume): the run's budget.
  r = Run("-q solve " + Path("room.glb") + " --memory-limit 64GiB --max-iterations 2 --resume " + store +
          " --stats " + Path("resumed.json") + " -o " + Path("resumed.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json resumed = nlohmann::json::parse(ReadFile(Path("resumed.json")));
  EXPECT_EQ(resumed["memory_plan"], "resumed: given");
  EXPECT_EQ(resumed["mem_budget_bytes"].get<uint64_t>(), budget);
  EXPECT_EQ(resumed["resumed_from_iteration"].get<int>(), 2);
  EXPECT_EQ(ReadFile(Path("resumed.glb")), ReadFile(Path("out.glb")));

  // Too little for even the visibility structure and the floor: refused in
  // one line, before the solve, naming the least it needs; the standard
  // solver asked for by name is warned and runs.
  r = Run("solve " + Path("room.glb") + " --memory-limit 1MiB -o " + Path("none.glb"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("out of core they need at least"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("input polys"), std::string::npos) << "solved before refusing: " << r.err;
  EXPECT_FALSE(std::filesystem::exists(Path("none.glb")));
  r = Run("-q solve " + Path("room.glb") + " --algorithm hrc --memory-limit 1MiB --max-iterations 1");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the solve may be killed"), std::string::npos) << r.err;
  // --memory none: in core whatever the limit.
  r = Run("-q solve " + Path("room.glb") + " --memory none --memory-limit 1MiB --max-iterations 1 --stats " +
          Path("none.json"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(Path("none.json")))["memory_plan"], "none");
}

// Cluster simplification for a view: one cluster of the Cornell box at an
// absurd pixel count (the box's clusters are large in its own view), its
// box written, the lit scene still every input polygon; misuse refused.
TEST_F(CliTest, ShootingSolverSimplifiesClustersForAView) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  RunResult r = Run("-q solve " + Path("c.glb") + " --algorithm shoot --view scene --view-pixels 1e6 -o " +
                    Path("lit.glb") + " --boxes " + Path("boxes.glb") + " --stats " + Path("s.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json s = nlohmann::json::parse(ReadFile(Path("s.json")));
  const uint64_t clusters = s["simplified_clusters"].get<uint64_t>();
  EXPECT_GE(clusters, 1u);
  EXPECT_GT(s["simplified_polygons"].get<uint64_t>(), 0u);
  r = Run("info " + Path("boxes.glb") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Six quads a cluster as written (two triangles each); read back, boxes
  // whose faces cover one another's are cut (ValidateScene), so the count
  // is of the file's own indices.
  {
    const std::string glb = ReadFile(Path("boxes.glb"));
    ASSERT_GT(glb.size(), 20u);
    uint32_t json_bytes = 0;
    std::memcpy(&json_bytes, glb.data() + 12, sizeof json_bytes);
    const nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_bytes));
    uint64_t indices = 0;
    for (const auto& mesh : j["meshes"])
      for (const auto& primitive : mesh["primitives"])
        indices += j["accessors"][primitive["indices"].get<size_t>()]["count"].get<uint64_t>();
    EXPECT_EQ(indices, 36 * clusters);
  }
  EXPECT_GE(nlohmann::json::parse(r.out)["input_polygons"].get<uint64_t>(), 6 * clusters);
  r = Run("info " + Path("lit.glb") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GE(nlohmann::json::parse(r.out)["input_polygons"].get<uint64_t>(), 17u);
  // Nothing is small at a tenth of a pixel: no cluster simplified.
  r = Run("-q solve " + Path("c.glb") + " --algorithm shoot --view scene --view-pixels 0.1 --stats " + Path("s0.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(Path("s0.json")))["simplified_clusters"].get<uint64_t>(), 0u);
  r = Run("solve " + Path("c.glb") + " --view scene");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--view needs --algorithm shoot"), std::string::npos) << r.err;
  r = Run("solve " + Path("c.glb") + " --algorithm shoot --boxes " + Path("b.glb"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--boxes needs --view"), std::string::npos) << r.err;
  r = Run("solve " + Path("c.glb") + " --algorithm shoot --view 1,2,3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("1,2,3"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(Path("b.glb")));
}

}  // namespace
}  // namespace hrad

namespace {

// hrad solve --store / --resume through the binary: the recorded command
// is run again without a scene, refusals are one line with exit 1, and
// the statistics carry the store's figures.
TEST_F(CliTest, NonFiniteSolverOptionsAreRefused) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  for (const char* option : {"--tolerance nan", "--tolerance -1", "--epsilon inf", "--min-area nan"}) {
    RunResult r = Run("-q solve " + Path("c.glb") + " " + option + " -o " + Path("nan.glb"));
    EXPECT_EQ(r.exit_code, 1) << option;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << option << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(Path("nan.glb"))) << option;
  }
}

TEST_F(CliTest, StoreAndResume) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  ASSERT_EQ(Run("generate furnace --reflectance 0.5 -o " + Path("f.glb")).exit_code, 0);
  RunResult whole = Run("-q solve " + Path("c.glb") + " --algorithm shoot -o " + Path("whole.glb"));
  ASSERT_EQ(whole.exit_code, 0) << whole.err;

  const std::string store = Path("store");
  RunResult first = Run("-q solve " + Path("c.glb") + " --algorithm shoot --store " + store + " -o " +
                        Path("stored.glb") + " --stats " + Path("s1.json") + " --iteration-log " + Path("log.jsonl"));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const nlohmann::json s1 = nlohmann::json::parse(ReadFile(Path("s1.json")));
  EXPECT_GE(s1["checkpoints"].get<int>(), 1);
  EXPECT_GT(s1["store_compression_ratio"].get<double>(), 1.0);
  EXPECT_GT(s1["store_bytes"].get<uint64_t>(), 0u);
  EXPECT_EQ(ReadFile(Path("whole.glb")), ReadFile(Path("stored.glb")));
  for (const char* field : {"\"store_bytes\"", "\"store_pages_written\"", "\"store_compression_ratio\"", "\"store_io_s\""})
    EXPECT_NE(ReadFile(Path("log.jsonl")).find(field), std::string::npos) << field;

  // The same folder for a fresh run: refused, the checkpoint kept.
  RunResult again = Run("-q solve " + Path("c.glb") + " --algorithm shoot --store " + store);
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("resume"), std::string::npos) << again.err;
  EXPECT_EQ(std::count(again.err.begin(), again.err.end(), '\n'), 1) << again.err;

  // --resume without a scene runs the recorded command: its outputs again.
  std::filesystem::remove(Path("stored.glb"));
  RunResult resumed = Run("-q solve --resume " + store);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(ReadFile(Path("whole.glb")), ReadFile(Path("stored.glb")));
  const nlohmann::json s2 = nlohmann::json::parse(ReadFile(Path("s1.json")));
  EXPECT_EQ(s2["resumed_from_iteration"], s1["iterations"]);
  EXPECT_GT(s2["store_pages_read"].get<int>(), 0);

  // Another scene, other options: one line each, exit 1.
  for (const std::string& args : {Path("f.glb") + " --algorithm shoot", Path("c.glb") + " --algorithm shoot --epsilon 3e-4",
                                   Path("c.glb") + " --algorithm hrc"}) {
    RunResult r = Run("-q solve " + args + " --resume " + store);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(store), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }

  // Not a store, and a damaged one.
  std::filesystem::create_directories(Path("empty"));
  RunResult not_store = Run("-q solve --resume " + Path("empty"));
  EXPECT_EQ(not_store.exit_code, 1);
  EXPECT_NE(not_store.err.find(Path("empty")), std::string::npos) << not_store.err;
  {
    const std::string data = store + "/data.mdb";
    std::string bytes = ReadFile(data);
    ASSERT_GT(bytes.size(), 8192u);
    for (size_t i = 4096; i < bytes.size(); i += 3) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
    std::ofstream(data, std::ios::binary | std::ios::trunc) << bytes;
  }
  RunResult damaged = Run("-q solve " + Path("c.glb") + " --algorithm shoot --resume " + store);
  EXPECT_NE(damaged.exit_code, 0);
  EXPECT_LT(damaged.exit_code, 128) << "crashed: " << damaged.err;
  EXPECT_NE(damaged.err.find("store"), std::string::npos) << damaged.err;
}

}  // namespace

namespace {

// Bytes of the store's file damaged anywhere (64 at a time, across the part
// in use): a resume either gives the undamaged result (the damage was in
// pages the store no longer uses) or stops with one line naming the store,
// exit 1. Never a crash, never another result.
TEST_F(CliTest, DamagedStoreIsNeverReadAsData) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb")).exit_code, 0);
  const std::string store = Path("store");
  RunResult first = Run("-q solve " + Path("c.glb") + " --store " + store + " --checkpoint-share 0 -o " +
                        Path("whole.glb"));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const std::string good = ReadFile(store + "/data.mdb");
  const std::string whole = ReadFile(Path("whole.glb"));
  // The part in use: up to the last page that is not zero (the file is
  // reserved ahead). Where the last checkpoint's pages lie in it depends on
  // how many commits freed pages before it, so the 24 places are spread
  // over all of it.
  size_t used = good.size();
  auto zero_page = [&](size_t end) {
    return std::all_of(good.begin() + static_cast<long>(end - 4096), good.begin() + static_cast<long>(end),
                       [](char c) { return c == '\0'; });
  };
  while (used > 8192 && zero_page(used)) used -= 4096;
  ASSERT_GT(used, 8192u + 24 * 64);
  const size_t stride = (used - 8192) / 24;
  int refused = 0, same = 0;
  for (size_t offset = 8192; offset + 64 <= used; offset += stride) {
    std::string bytes = good;
    for (size_t i = offset; i < offset + 64; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0xFF);
    std::ofstream(store + "/data.mdb", std::ios::binary | std::ios::trunc) << bytes;
    std::filesystem::remove(Path("resumed.glb"));
    RunResult r = Run("-q solve " + Path("c.glb") + " --resume " + store + " -o " + Path("resumed.glb"));
    if (r.exit_code == 0) {
      EXPECT_EQ(ReadFile(Path("resumed.glb")), whole) << "damage at " << offset << " changed the result";
      ++same;
    } else {
      EXPECT_EQ(r.exit_code, 1) << "damage at " << offset << ": " << r.err;
      EXPECT_NE(r.err.find("hrad: error: store " + store + ": "), std::string::npos) << r.err;
      ++refused;
    }
  }
  std::ofstream(store + "/data.mdb", std::ios::binary | std::ios::trunc) << good;
  EXPECT_GT(refused, 0) << "no damage reached the checkpoint: the test does not test";
  std::printf("%d damaged stores refused, %d resumed to the same result\n", refused, same);
}

}  // namespace

namespace {

// Command-line habits (issue 17): global options after the subcommand too,
// and the iteration log on standard output (JSON lines only: the table and
// warnings go to stderr).
TEST_F(CliTest, GlobalOptionsAfterTheSubcommandAndTheIterationLogOnStdout) {
  ASSERT_EQ(Run("generate cornell -o " + Path("c.glb") + " --quiet").exit_code, 0);
  RunResult r = Run("solve " + Path("c.glb") + " --quiet --iteration-log -");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  int iterations = 0;
  while (std::getline(lines, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);  // throws (fails) on anything else
    EXPECT_EQ(j["iteration"].get<int>(), ++iterations);
  }
  EXPECT_GT(iterations, 2);
  EXPECT_NE(r.err.find("iterations " + std::to_string(iterations)), std::string::npos) << r.err;
  EXPECT_EQ(Run("solve " + Path("c.glb") + " --no-such-option").exit_code, 1);
}

// A two-sided scene (back-to-back coincident polygons) can be scored: each
// reference point lands on the twin that faces its way, in the reference
// (paths go on from it) and in hrad compare. Before, a quarter of the
// points "did not lie on" the lit scene and compare refused it; and the
// reference, ending paths on the twins' backs, was 37% too dark.
TEST_F(CliTest, TwoSidedScenesAreScored) {
  ASSERT_EQ(Run("-q generate hardcase two-sided -o " + Path("t.glb")).exit_code, 0);
  ASSERT_EQ(Run("-q solve " + Path("t.glb") + " -o " + Path("lit.glb")).exit_code, 0);
  ASSERT_EQ(Run("-q reference " + Path("t.glb") + " -o " + Path("ref.json") + " --points 400 --paths 256").exit_code,
            0);
  RunResult r = Run("compare " + Path("lit.glb") + " " + Path("ref.json") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["missed_points"].get<int>(), 0) << r.out;
  EXPECT_LT(std::abs(j["mean_error"].get<double>()), 0.05) << r.out;  // measured +0.3% at 2,000 x 1,024
}

}  // namespace

namespace {

// A scene with no polygons is refused, naming the file, by every command
// that needs polygons; hrad info describes it, without infinite bounds.
TEST_F(CliTest, AnEmptySceneIsRefusedWhereAResultNeedsPolygons) {
  std::ofstream(Path("empty.gltf")) << R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[]}],"scene":0})";
  for (const std::string& command : {"solve " + Path("empty.gltf"), "reference " + Path("empty.gltf") + " -o " + Path("r.json"),
                                     "render " + Path("empty.gltf") + " -o " + Path("e.png") + " --camera 0,0,5,0,0,0,0,1,0,0.8"}) {
    RunResult r = Run(command);
    EXPECT_EQ(r.exit_code, 1) << command;
    EXPECT_NE(r.err.find(Path("empty.gltf") + ": the scene has no polygons"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(Path("r.json")));
  const nlohmann::json info = Info(Path("empty.gltf"));
  EXPECT_EQ(info["input_polygons"].get<int>(), 0);
  EXPECT_TRUE(info["bounds_min"].is_null());
}

}  // namespace

namespace {

// NaN, infinity and out-of-range numbers are refused in one line naming the
// option, before anything is read or solved (`--tolerance nan` used to run
// 2,000 iterations and exit 0; `--width -3` threw out of the image code).
TEST_F(CliTest, NumericOptionsRefuseNanInfinityAndOutOfRange) {
  ASSERT_EQ(Run("-q generate cornell -o " + Path("c.glb")).exit_code, 0);
  const std::string solve = "solve " + Path("c.glb") + " ";
  const std::pair<std::string, std::string> cases[] = {
      {solve + "--tolerance nan", "--tolerance: must be a number >= 0, not nan"},
      {solve + "--epsilon inf", "--epsilon: must be a number > 0, not inf"},
      {solve + "--epsilon 0", "--epsilon: must be a number > 0, not 0"},
      {solve + "--min-area -1", "--min-area: must be a number >= 0, not -1"},
      {solve + "--variation-tolerance nan", "--variation-tolerance: must be a number >= 0, not nan"},
      {solve + "--checkpoint-share nan", "--checkpoint-share: must be a number in [0, 0.9], not nan"},
      {solve + "--checkpoint-share 1", "--checkpoint-share: must be a number in [0, 0.9], not 1"},
      {solve + "--exposure -inf", "--exposure: must be a number > 0, not -inf"},
      {solve + "--view-pixels nan", "--view-pixels: must be a number > 0, not nan"},
      {solve + "--width -3 --image " + Path("x.png"), "--width: Value -3 not in range 1 to 16384"},
      {solve + "--max-iterations 0", "--max-iterations: Value 0 not in range 1 to 100000000"},
      {"render " + Path("c.glb") + " -o " + Path("x.png") + " --exposure nan", "--exposure: must be a number > 0, not nan"},
      {"generate furnace --reflectance nan -o " + Path("f.glb"), "--reflectance must be in [0, 1)"},
      {"batch " + Path("c.glb") + " -o " + Path("out") + " --jobs 0", "--jobs: Value 0 not in range 1 to 256"},
  };
  for (const auto& [args, message] : cases) {
    RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find("hrad: error: " + message), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(Path("x.png")));
  EXPECT_FALSE(std::filesystem::exists(Path("f.glb")));
}

}  // namespace
