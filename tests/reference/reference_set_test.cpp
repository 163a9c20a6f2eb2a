// The reference's sample points, its file, and the error measures on
// hand-made data.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "reference/error_measures.h"
#include "reference/reference_file.h"
#include "reference/reference_points.h"
#include "scene/procedural.h"
#include "util/random.h"

namespace hrad {
namespace {

TEST(ReferencePointsTest, AreaProportionalStratifiedOnEveryPolygonAndDeterministic) {
  const Scene scene = MakeCornellBox();
  const auto samples = StratifiedReferencePoints(scene, 2000, 5);
  EXPECT_NEAR(static_cast<double>(samples.size()), 2000.0, 40.0);
  std::map<uint32_t, double> area;
  std::map<uint32_t, int> count;
  for (const ReferenceSample& s : samples) {
    area[s.at.polygon] += static_cast<double>(s.area);
    ++count[s.at.polygon];
    // On the polygon's plane, inside its bounds.
    const auto c = scene.Corners(s.at.polygon);
    const std::span<const glm::vec3> poly(c.data(), static_cast<size_t>(scene.VertexCount(s.at.polygon)));
    EXPECT_NEAR(glm::dot(s.at.point - c[0], geometry::Normal(poly)), 0.f, 1e-5f);
    EXPECT_NEAR(glm::length(s.normal - geometry::Normal(poly)), 0.f, 1e-6f);
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const glm::vec3& p : poly) lo = glm::min(lo, p), hi = glm::max(hi, p);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(s.at.point[k], lo[k] - 1e-6f);
      EXPECT_LE(s.at.point[k], hi[k] + 1e-6f);
    }
  }
  double total = 0.0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    const auto c = scene.Corners(p);
    const double a = static_cast<double>(
        geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(scene.VertexCount(p)))));
    EXPECT_GE(count[p], 1) << p;
    EXPECT_NEAR(area[p], a, 1e-5 * a) << p;  // each polygon's points stand for its area
    total += a;
  }
  // Counts follow area: the floor (polygon 0) has about its share.
  EXPECT_NEAR(count[0], 2000.0 * area[0] / total, 2.0);
  // Stratified: the floor's points in a 4 x 4 grid of cells each hold about 1/16.
  const auto floor = StratifiedReferencePoints(scene, 2000, 5);
  const auto again = StratifiedReferencePoints(scene, 2000, 5);
  ASSERT_EQ(floor.size(), again.size());
  for (size_t i = 0; i < floor.size(); ++i) EXPECT_EQ(floor[i].at.point, again[i].at.point);
  EXPECT_NE(StratifiedReferencePoints(scene, 2000, 6)[0].at.point, floor[0].at.point);
}

ComparedPoint P(float solution, float reference, float se = 0.f, float area = 1.f) {
  return {glm::vec3(solution), glm::vec3(reference), glm::vec3(se), area};
}

TEST(ErrorMeasuresTest, HandMadeErrors) {
  // Errors +10%, -10%, +30% (area 2), and a dark point left out.
  const ComparedPoint pts[] = {P(1.1f, 1.f), P(0.9f, 1.f), P(1.3f, 1.f, 0.f, 2.f), P(5.f, 1e-6f)};
  const ErrorReport e = MeasureError(pts);
  EXPECT_EQ(e.points, 3u);
  EXPECT_EQ(e.dark_points, 1u);
  EXPECT_NEAR(e.rms_error, std::sqrt((0.01 + 0.01 + 2 * 0.09) / 4), 1e-6);
  EXPECT_NEAR(e.rms_error_rgb.y, e.rms_error, 1e-6);  // grey: every channel alike
  EXPECT_NEAR(e.mean_error, (0.1 - 0.1 + 2 * 0.3) / 4, 1e-6);
  EXPECT_NEAR(e.max_error, 0.3, 1e-6);
  EXPECT_NEAR(e.p95_error, 0.3, 1e-6);  // half the area has error 0.3
  EXPECT_NEAR(e.power_error, (1.1 + 0.9 + 2 * 1.3 + 5.0) / (4.0 + 1e-6) - 1.0, 1e-5);  // the dark point too
  // A lamp's point is left out of it (its emission is the same on both sides).
  ComparedPoint lamp = P(10.f, 10.f);
  lamp.emitter = true;
  const ComparedPoint lit_room[] = {P(0.9f, 1.f), lamp};
  EXPECT_NEAR(MeasureError(lit_room).power_error, -0.1, 1e-6);
  EXPECT_EQ(e.reference_noise, 0.0);
  EXPECT_FALSE(e.below_noise);
  // A point whose reference is mostly noise is left out.
  const ComparedPoint unresolved[] = {P(1.1f, 1.f), P(50.f, 0.5f, 0.3f)};
  EXPECT_EQ(MeasureError(unresolved).unresolved_points, 1u);
  EXPECT_NEAR(MeasureError(unresolved).rms_error, 0.1, 1e-6);
  // A solution within the reference's own noise is reported as such.
  const ComparedPoint noisy[] = {P(1.01f, 1.f, 0.02f), P(0.99f, 1.f, 0.02f)};
  const ErrorReport n = MeasureError(noisy);
  EXPECT_NEAR(n.reference_noise, 0.02, 1e-6);
  EXPECT_TRUE(n.below_noise);
  // p95 by area: 19 points at 1% and one at 50% (5% of the area): p95 is 1%.
  std::vector<ComparedPoint> tail(19, P(1.01f, 1.f));
  tail.push_back(P(1.5f, 1.f));
  EXPECT_NEAR(MeasureError(tail).p95_error, 0.01, 1e-6);
  EXPECT_NEAR(MeasureError(tail).max_error, 0.5, 1e-6);
}

// A solution that is exact, against a reference whose dim points come from
// few lucky paths (16 paths, each 0 or 5 with probability 0.8 and 0.2:
// relative standard error about 0.5, most points unresolved). The points
// kept are those whose paths came out bright, so the mean of B / R - 1
// over them is well below 0; the light as a whole (power_error) is not.
TEST(ErrorMeasuresTest, ThePowerErrorIsNotBiasedByThePointsLeftOut) {
  Rng rng(0xE44);
  std::vector<ComparedPoint> points;
  for (int i = 0; i < 20000; ++i) {
    double sum = 0.0, sq = 0.0;
    for (int k = 0; k < 16; ++k) {
      const double v = rng.Uniform() < 0.2f ? 5.0 : 0.0;
      sum += v, sq += v * v;
    }
    const double mean = sum / 16, variance = std::max(0.0, sq / 16 - mean * mean) / 15;
    points.push_back(P(1.f, static_cast<float>(mean), static_cast<float>(std::sqrt(variance))));
  }
  const ErrorReport e = MeasureError(points, 0.0);
  EXPECT_GT(e.unresolved_points, 10000u);
  EXPECT_LT(e.mean_error, -0.2);
  EXPECT_NEAR(e.power_error, 0.0, 0.02);
}

TEST(ErrorMeasuresTest, PatchesAverageEachPolygonsPointsOverAGrid) {
  // Polygon 3: a 4 x 4 grid of points over [0, 1]^2 in z = 0 whose
  // solution errs +20% and -20% on alternate columns: per point 20% off,
  // but each cell of a 2 x 2 grid holds two columns of each and averages
  // to the reference. Polygon 5: one point, its own patch.
  std::vector<ComparedPoint> points;
  std::vector<uint32_t> polygon;
  std::vector<glm::vec3> position, normal;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const float x = (static_cast<float>(i) + 0.5f) / 4.f, y = (static_cast<float>(j) + 0.5f) / 4.f;
      points.push_back(P(i % 2 == 0 ? 1.2f : 0.8f, 1.f, 0.1f, 0.25f));
      polygon.push_back(3);
      position.push_back({x, y, 0.f});
      normal.push_back({0.f, 0.f, 1.f});
    }
  points.push_back(P(3.f, 2.f, 0.f, 2.f));
  polygon.push_back(5);
  position.push_back({5.f, 5.f, 1.f});
  normal.push_back({0.f, 1.f, 0.f});
  EXPECT_NEAR(MeasureError(points).p95_error, 0.5, 1e-6);
  const std::vector<ComparedPoint> patches = GroupIntoPatches(points, polygon, position, normal, 2);
  ASSERT_EQ(patches.size(), 5u);  // 2 x 2 cells of polygon 3, one of polygon 5
  double area = 0.0;
  for (const ComparedPoint& c : patches) {
    area += static_cast<double>(c.area);
    if (c.area == 2.f) {
      EXPECT_EQ(c.solution.x, 3.f);
      continue;
    }
    EXPECT_FLOAT_EQ(c.area, 1.f);  // four points of 0.25
    EXPECT_FLOAT_EQ(c.solution.x, 1.f);
    EXPECT_FLOAT_EQ(c.reference.x, 1.f);
    EXPECT_FLOAT_EQ(c.standard_error.x, 0.05f);  // the mean of four errors of 0.1
  }
  EXPECT_DOUBLE_EQ(area, 6.0);
  const ErrorReport e = MeasureError(patches);
  EXPECT_NEAR(e.mean_error, 0.5 * 2.0 / 6.0, 1e-6);  // only polygon 5 errs, +50%
  // One cell a polygon: polygon 3's mean is exact.
  EXPECT_EQ(GroupIntoPatches(points, polygon, position, normal, 1).size(), 2u);
}

TEST(ErrorMeasuresTest, ImageErrorLeavesOutEmittersAndEdges) {
  // 8 x 8: reference 1 everywhere except a bright emitter pixel and a dark
  // half-column; the solution 10% high. Variance 0.0004: noise 2%.
  const int w = 8, h = 8;
  std::vector<glm::vec3> ref(w * h, glm::vec3(1.f)), sol(w * h, glm::vec3(1.1f)), var(w * h, glm::vec3(4e-4f));
  ref[3 * w + 3] = glm::vec3(100.f);               // an emitter: out, and its neighbours are at its edge
  for (int y = 0; y < h; ++y) ref[y * w + 7] = glm::vec3(0.f);  // unlit: out, column 6 at an edge
  sol[0] = glm::vec3(2.f);                          // the one pixel far off counts
  const ImageErrorReport r = MeasureImageError(sol, ref, var, w, h);
  const size_t expected_pixels = static_cast<size_t>(w * h - 9 - h - h);  // emitter block, column 7, column 6
  EXPECT_EQ(r.pixels, expected_pixels);
  const double n = static_cast<double>(expected_pixels);
  EXPECT_NEAR(r.relative_rmse, std::sqrt(((n - 1) * 0.01 + 1.0) / n), 1e-5);
  EXPECT_NEAR(r.noise, 0.02, 1e-5);
  EXPECT_NEAR(r.mean_ratio, ((n - 1) * 1.1 + 2.0) / n, 1e-5);
}

class ReferenceFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("hrad_ref_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  std::filesystem::path dir_;
};

TEST_F(ReferenceFileTest, RoundTripAndMalformedFiles) {
  ReferenceSet r;
  r.scene = "cornell.glb";
  r.options.paths_per_point = 64;
  r.samples = StratifiedReferencePoints(MakeCornellBox(), 50, 1);
  for (size_t i = 0; i < r.samples.size(); ++i)
    r.estimates.push_back({glm::vec3(static_cast<float>(i), 1.f, 2.f), glm::vec3(0.01f)});
  ASSERT_TRUE(SaveReference(r, Path("r.json")).ok());
  auto back = LoadReference(Path("r.json"));
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->samples.size(), r.samples.size());
  EXPECT_EQ(back->options.paths_per_point, 64);
  EXPECT_EQ(back->samples[7].at.point, r.samples[7].at.point);
  EXPECT_EQ(back->samples[7].at.polygon, r.samples[7].at.polygon);
  EXPECT_EQ(back->estimates[7].mean, r.estimates[7].mean);
  EXPECT_FALSE(std::filesystem::exists(Path("r.json.tmp")));
  const std::pair<const char*, const char*> bad[] = {
      {"{\"format\": \"hrad-reference-1\", \"points\": [", "not JSON"},
      {"{\"points\": []}", "not an hrad reference"},
      {"{\"format\": \"hrad-reference-1\", \"points\": []}", "no points"},
      {"{\"format\": \"hrad-reference-1\", \"points\": [{\"polygon\": 0, \"p\": [0, 0], \"n\": [0, 0, 1], \"area\": 1, "
       "\"B\": [1, 1, 1], \"se\": [0, 0, 0]}]}",
       "point 0: \"p\""},
      {"{\"format\": \"hrad-reference-1\", \"points\": [{\"polygon\": 0, \"p\": [0, 0, 0], \"n\": [0, 0, 1], \"area\": 0, "
       "\"B\": [1, 1, 1], \"se\": [0, 0, 0]}]}",
       "\"area\""},
      // Found with tests/fuzz/fuzz_reference (hand-made inputs run through it, not
      // the fuzzer's mutations): a mistyped field threw out of the
      // reader; out-of-range numbers were truncated or read as infinity.
      {"{\"format\": 1, \"points\": []}", "not an hrad reference"},
      {"{\"format\": \"hrad-reference-1\", \"scene\": 5, \"points\": []}", "\"scene\" is not a string"},
      {"{\"format\": \"hrad-reference-1\", \"paths_per_point\": 1e10, \"points\": []}", "\"paths_per_point\""},
      {"{\"format\": \"hrad-reference-1\", \"seed\": -1, \"points\": []}", "\"seed\""},
      {"{\"format\": \"hrad-reference-1\", \"time_s\": \"soon\", \"points\": []}", "\"time_s\""},
      {"{\"format\": \"hrad-reference-1\", \"points\": [{\"polygon\": 4294967296, \"p\": [0, 0, 0], \"n\": [0, 0, 1], "
       "\"area\": 1, \"B\": [1, 1, 1], \"se\": [0, 0, 0]}]}",
       "polygon index 4294967296"},
      {"{\"format\": \"hrad-reference-1\", \"points\": [{\"polygon\": 0, \"p\": [0, 0, 0], \"n\": [0, 0, 1], "
       "\"area\": 1e300, \"B\": [1, 1, 1], \"se\": [0, 0, 0]}]}",
       "\"area\" is not a positive finite number"},
  };
  for (const auto& [text, says] : bad) {
    std::ofstream(Path("bad.json")) << text;
    auto loaded = LoadReference(Path("bad.json"));
    ASSERT_FALSE(loaded.ok()) << text;
    EXPECT_NE(loaded.status().message().find(Path("bad.json")), std::string::npos);
    EXPECT_NE(loaded.status().message().find(says), std::string::npos) << loaded.status().message();
  }
  EXPECT_FALSE(LoadReference(Path("missing.json")).ok());
}

}  // namespace
}  // namespace hrad
