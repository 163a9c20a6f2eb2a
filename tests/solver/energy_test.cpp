// Energy checks of the standard solver: balance in a closed Cornell box,
// no gain in the hard cases, reciprocity of surface links, and the
// statistics' memory figures.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hrad/solver.h"
#include "scene/procedural.h"
#include "furnished_room.h"
#include "scene/scene_sink.h"
#include "solver/hrc_solver.h"
#include "transport/form_factor.h"
#include "util/random.h"
#include "visibility/visibility.h"

#include <glm/geometric.hpp>

namespace hrad {
namespace {

struct Power {
  glm::dvec3 emitted{0.0}, absorbed{0.0};
};

Power Balance(const Scene& scene, const Solution& solution) {
  Power p;
  solution.ForEachLeaf([&](const LeafPatch& leaf) {
    const Material& m = scene.MaterialOf(leaf.polygon);
    const double a = static_cast<double>(leaf.area);
    p.emitted += glm::dvec3(m.emission) * a;
    p.absorbed += (glm::dvec3(1.0) - glm::dvec3(m.reflectance)) * glm::dvec3(leaf.irradiance) * a;
  });
  return p;
}

void ExpectSane(const Solution& solution) {
  solution.ForEachLeaf([&](const LeafPatch& leaf) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(std::isfinite(leaf.radiosity[c])) << "polygon " << leaf.polygon;
      ASSERT_GE(leaf.radiosity[c], 0.f) << "polygon " << leaf.polygon;
      ASSERT_GE(leaf.irradiance[c], 0.f) << "polygon " << leaf.polygon;
    }
  });
}

// The Cornell box with its open front closed by a black (absorbing) quad:
// everything emitted is absorbed somewhere, and what the black quad absorbs
// is what would have left through the opening. `with_boxes` false drops the
// two boxes (the last ten polygons).
Scene ClosedCornellBox(bool with_boxes) {
  Scene s = MakeCornellBox();
  if (!with_boxes) {
    s.polygons.resize(s.polygons.size() - 10);
    s.polygon_material.resize(s.polygons.size());
  }
  const uint32_t black = s.AddMaterial({"opening", glm::vec3(0.f), glm::vec3(0.f)});
  const uint32_t a = s.AddVertex({0.f, 0.f, 0.f}), b = s.AddVertex({0.556f, 0.f, 0.f}),
                 c = s.AddVertex({0.556f, 0.5488f, 0.f}), d = s.AddVertex({0.f, 0.5488f, 0.f});
  s.AddQuad(a, b, c, d, black);  // faces +z, into the box
  return s;
}

// What leaves every leaf by ray casting (`rays` cosine-distributed rays a
// leaf, stratified points and directions; independent of the solver's
// links): .escaped through the scene's openings (a ray that hits nothing),
// .on_backs onto polygons' backs (one-sided surfaces absorb there what the
// solver never counts as irradiance). Power in W, per channel: a leaf's
// radiosity times its area times the share of its rays.
struct Leaving {
  glm::dvec3 escaped{0.0}, on_backs{0.0};
};
Leaving LeavingPower(const Scene& scene, const Solution& solution, int rays) {
  VisibilityOptions by_side;
  by_side.hits_by_side = true;  // of two coincident twins, the one facing the ray
  auto visibility = Visibility::Build(scene, by_side);
  EXPECT_TRUE(visibility.ok());
  Leaving out;
  // A leaf that carries much of the power (a small bright light) gets rays
  // in proportion: 256 alone left its escape share 3% uncertain, the whole
  // balance of the tiny light with it (0.972 there, 1.001 with 1,024).
  double total = 0.0;
  solution.ForEachLeaf([&](const LeafPatch& leaf) {
    total += static_cast<double>(leaf.area) * static_cast<double>(std::max({leaf.radiosity.x, leaf.radiosity.y, leaf.radiosity.z}));
  });
  uint64_t seed = 1;
  solution.ForEachLeaf([&](const LeafPatch& leaf) {
    const glm::vec3 n = geometry::Normal(std::span<const glm::vec3>(leaf.corners));
    const glm::vec3 t1 = glm::normalize(glm::cross(n, std::abs(n.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0)));
    const glm::vec3 t2 = glm::cross(n, t1);
    const double share = total > 0.0 ? static_cast<double>(leaf.area) *
                                           static_cast<double>(std::max({leaf.radiosity.x, leaf.radiosity.y, leaf.radiosity.z})) / total
                                     : 0.0;
    const int count = rays + static_cast<int>(256.0 * rays * share);
    const std::vector<glm::vec3> points = transport::StratifiedPoints(leaf.corners, count, seed++);
    std::vector<Ray> batch(static_cast<size_t>(count));
    Rng rng(seed * 7919);
    for (size_t i = 0; i < batch.size(); ++i) {
      const float u1 = static_cast<float>(rng.Uniform()), u2 = static_cast<float>(rng.Uniform());
      const float r = std::sqrt(u1), phi = 6.2831853f * u2;
      const glm::vec3 dir = r * std::cos(phi) * t1 + r * std::sin(phi) * t2 + std::sqrt(1.f - u1) * n;
      batch[i] = {points[i] + 1e-4f * n, dir, INFINITY};
    }
    // The nearest front and the nearest back along each ray: a back strictly
    // nearer than any front (not a two-sided surface's coincident twin)
    // takes the ray.
    std::vector<Ray> back_batch = batch;
    for (Ray& r : batch) r.side = Ray::Side::kFront;
    for (Ray& r : back_batch) r.side = Ray::Side::kBack;
    std::vector<Hit> fronts(batch.size()), back_hits(batch.size());
    (*visibility)->Intersect(batch, fronts);
    (*visibility)->Intersect(back_batch, back_hits);
    int misses = 0, backs = 0;
    for (size_t i = 0; i < fronts.size(); ++i) {
      const float tf = fronts[i].hit() ? fronts[i].t : INFINITY, tb = back_hits[i].hit() ? back_hits[i].t : INFINITY;
      if (!std::isfinite(tf) && !std::isfinite(tb)) {
        ++misses;
      } else if (tb < tf - 1e-5f) {
        ++backs;
      }
    }
    const glm::dvec3 power = glm::dvec3(leaf.radiosity) * static_cast<double>(leaf.area);
    out.escaped += power * (static_cast<double>(misses) / count);
    out.on_backs += power * (static_cast<double>(backs) / count);
  });
  return out;
}

// Power (W, per channel) that leaves the scene through its openings.
glm::dvec3 EscapedPower(const Scene& scene, const Solution& solution, int rays) {
  return LeavingPower(scene, solution, rays).escaped;
}


// The Cornell box as published, open at the front, with its two boxes:
// absorbed + escaped = emitted. What escapes is estimated by ray casting.
// At epsilon 1e-5: 0.992 of the emitted power (4, 16 or 64 visibility rays
// alike); at the default 1e-4 the refinement is coarser and 0.984.
TEST(EnergyTest, OpenCornellBoxBalancesAbsorbedAndEscapedPower) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions options;
  options.tolerance = 1e-4;
  options.epsilon = 1e-5;
  SolveStats stats;
  auto solution = Solve(scene, options, &stats);
  ASSERT_TRUE(solution.ok()) << solution.status().message();
  ExpectSane(**solution);
  const Power p = Balance(scene, **solution);
  const glm::dvec3 escaped = EscapedPower(scene, **solution, 256);
  for (int c = 0; c < 3; ++c) {
    std::printf("channel %d: absorbed %.4f escaped %.4f of emitted\n", c, p.absorbed[c] / p.emitted[c],
                escaped[c] / p.emitted[c]);
    EXPECT_NEAR((p.absorbed[c] + escaped[c]) / p.emitted[c], 1.0, 0.01) << "channel " << c;
  }
}

class EnergyTest : public ::testing::TestWithParam<GatherMethod> {};

TEST_P(EnergyTest, EmptyClosedCornellBoxAbsorbsWhatItEmits) {
  Scene scene = ClosedCornellBox(false);
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions options;
  options.gather = GetParam();
  options.tolerance = 1e-4;
  SolveStats stats;
  auto solution = Solve(scene, options, &stats);
  ASSERT_TRUE(solution.ok()) << solution.status().message();
  EXPECT_TRUE(stats.converged);
  ExpectSane(**solution);
  const Power p = Balance(scene, **solution);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(p.absorbed[c] / p.emitted[c], 1.0, 0.01) << "channel " << c;
}

INSTANTIATE_TEST_SUITE_P(Gathers, EnergyTest, ::testing::Values(GatherMethod::kJacobi, GatherMethod::kGaussSeidel));

// An occluder that touches nothing: a closed cube floating in the closed,
// empty Cornell box. Occlusion moves light from the walls to the cube and
// must not lose any. (A cube resting on the floor loses 3.5% at 4 rays per
// link, 1% at 16: irradiance pushed onto the hidden floor under it is
// re-emitted into blocked rays. Open on issue 3.)
TEST(EnergyTest, FloatingOccluderKeepsTheBalance) {
  Scene scene = ClosedCornellBox(false);
  const uint32_t white = scene.polygon_material[0];
  const float lo = 0.18f, hi = 0.36f, y0 = 0.15f, y1 = 0.33f;
  const glm::vec3 p[8] = {{lo, y0, lo}, {hi, y0, lo}, {hi, y0, hi}, {lo, y0, hi},
                          {lo, y1, lo}, {hi, y1, lo}, {hi, y1, hi}, {lo, y1, hi}};
  uint32_t v[8];
  for (int i = 0; i < 8; ++i) v[i] = scene.AddVertex(p[i]);
  scene.AddQuad(v[0], v[1], v[2], v[3], white);  // bottom, facing -y
  scene.AddQuad(v[4], v[7], v[6], v[5], white);  // top, facing +y
  scene.AddQuad(v[0], v[4], v[5], v[1], white);
  scene.AddQuad(v[1], v[5], v[6], v[2], white);
  scene.AddQuad(v[2], v[6], v[7], v[3], white);
  scene.AddQuad(v[3], v[7], v[4], v[0], white);
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  // The balance holds in expectation over the visibility rays; one seed's
  // 16 rays per link leave it within about 1.5% (seeds 1-6: 0.979 to 1.012),
  // so the mean over four seeds is held to 1% and each seed to 3%.
  glm::dvec3 mean(0.0);
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    SolverOptions options;
    options.tolerance = 1e-4;
    options.visibility_samples = 16;
    options.seed = seed;
    auto solution = Solve(scene, options);
    ASSERT_TRUE(solution.ok()) << solution.status().message();
    ExpectSane(**solution);
    const Power p_out = Balance(scene, **solution);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(p_out.absorbed[c] / p_out.emitted[c], 1.0, 0.03) << "channel " << c << " seed " << seed;
      mean[c] += 0.25 * p_out.absorbed[c] / p_out.emitted[c];
    }
  }
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], 1.0, 0.01) << "channel " << c;
}

// Direct light only (one iteration), with the boxes: what arrives on all
// surfaces is what the light emits, whatever the number of visibility rays.
// Refinement decided on a few rays would drop unlucky occluded links and
// keep the lucky ones (9% lost with one ray per link, 3% with four).
TEST(EnergyTest, DirectLightIsNotBiasedBySparseVisibility) {
  Scene scene = ClosedCornellBox(true);
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  auto vis = Visibility::Build(scene);
  ASSERT_TRUE(vis.ok());
  for (int rays : {1, 4}) {
    SolverOptions options;
    options.visibility_samples = rays;
    HrcSolver solver(scene, **vis, options);
    solver.Refine();
    solver.Gather();
    solver.PushPull();
    const Hierarchy& h = solver.hierarchy();
    double emitted = 0.0, incident = 0.0;
    for (uint32_t e = 0; e < h.element_count(); ++e) {
      if (!h.IsLeaf(e)) continue;
      const double a = static_cast<double>(h.Area(e));
      emitted += static_cast<double>(scene.MaterialOf(h.element(e).polygon).emission.x) * a;
      incident += static_cast<double>(solver.state().element_irradiance[e].x) * a;
    }
    EXPECT_NEAR(incident / emitted, 1.0, 0.01) << rays << " rays per link";
  }
}

TEST(EnergyTest, JacobiAndGaussSeidelAgree) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions jacobi, gs;
  jacobi.tolerance = gs.tolerance = 1e-4;
  gs.gather = GatherMethod::kGaussSeidel;
  SolveStats sj, sg;
  auto a = Solve(scene, jacobi, &sj), b = Solve(scene, gs, &sg);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LE(sg.iterations, sj.iterations);  // Gauss-Seidel converges at least as fast
  // Same radiosity at the centre of every input polygon, within 2% of the brightest value.
  float b_max = 0.f;
  (*a)->ForEachLeaf([&](const LeafPatch& l) { b_max = std::max(b_max, l.radiosity.x); });
  for (uint32_t p = 0; p < scene.polygon_count(); ++p)
    for (float u : {0.3f, 0.7f})
      EXPECT_NEAR((*a)->RadiosityAt(p, u, 0.25f).x, (*b)->RadiosityAt(p, u, 0.25f).x, 0.02f * b_max) << p;
}

// `scene` solved by `algorithm` at the defaults (nullptr, with a failure,
// where it does not solve).
std::unique_ptr<Solution> SolveAtTheDefaults(const Scene& scene, Algorithm algorithm, SolveStats& stats) {
  SolverOptions options;
  options.algorithm = algorithm;
  auto solution = Solve(scene, options, &stats);
  EXPECT_TRUE(solution.ok()) << solution.status().message();
  return solution.ok() ? std::move(*solution) : nullptr;
}

// Each hard case (open, one light), both solvers at the defaults: finite
// and non-negative, absorbed at most what is emitted, under the power bound
// (SolveStats::energy_gain), converged.
TEST(EnergyTest, HardCasesGainNoEnergyAndStayFinite) {
  for (HardCase which : {HardCase::kSharedEdge, HardCase::kTinyBrightLight, HardCase::kCoplanarOverlap,
                         HardCase::kPiercingPolygon, HardCase::kTwoSided, HardCase::kTwoRooms}) {
    Scene scene = MakeHardCase(which);
    ASSERT_TRUE(ValidateScene(scene, "hard case").ok());
    for (Algorithm algorithm : {Algorithm::kHrc, Algorithm::kShoot}) {
      SolveStats stats;
      const std::unique_ptr<Solution> solution = SolveAtTheDefaults(scene, algorithm, stats);
      ASSERT_NE(solution, nullptr);
      ExpectSane(*solution);
      const Power p = Balance(scene, *solution);
      for (int c = 0; c < 3; ++c)
        if (p.emitted[c] > 0.0) {
          EXPECT_LE(p.absorbed[c], 1.01 * p.emitted[c]) << static_cast<int>(which) << " " << static_cast<int>(algorithm);
        }
      EXPECT_EQ(stats.energy_gain, 0.0) << static_cast<int>(which) << " " << static_cast<int>(algorithm);
      EXPECT_TRUE(stats.converged) << static_cast<int>(which) << " " << static_cast<int>(algorithm);
      // Absorbed + escaped + absorbed on backs against emitted, by ray
      // casting: within 1%. Measured (doc/solver.md, "Energy balance";
      // standard / shooting, 512 rays a leaf and more for bright ones):
      // shared edge 1.000 / 1.000, tiny light 0.999 / 0.999, coplanar
      // overlap 1.001 / 1.001 (1.109 before the larger polygon was cut
      // around the smaller), piercing 1.002 / 0.999, two rooms 1.000 /
      // 0.996. The two-sided Cornell box (0.993 / 0.988) is left to
      // OpenCornellBoxBalancesAbsorbedAndEscapedPower: the one-sided box
      // is 0.995 there, at epsilon 1e-5.
      const Leaving l = LeavingPower(scene, *solution, 512);
      std::printf("case %d, algorithm %d: balance %.4f, escaped %.4f, on backs %.4f (green)\n", static_cast<int>(which),
                  static_cast<int>(algorithm), (p.absorbed[1] + l.escaped[1] + l.on_backs[1]) / p.emitted[1],
                  l.escaped[1] / p.emitted[1], l.on_backs[1] / p.emitted[1]);
      if (which == HardCase::kTwoSided) continue;
      for (int c = 0; c < 3; ++c)
        if (p.emitted[c] > 0.0) {
          EXPECT_NEAR((p.absorbed[c] + l.escaped[c] + l.on_backs[c]) / p.emitted[c], 1.0, 0.01)
              << static_cast<int>(which) << " " << static_cast<int>(algorithm) << " channel " << c;
        }
    }
  }
}

// A furnished room, closed, standard solver at the defaults: everything its
// lamp emits is absorbed by fronts or lands on backs (the parts of
// polygons inside furniture reflect light that goes nowhere, about 0.9%).
// A cluster sent its mean radiosity, though what a link exchanges is the
// cluster's exposed parts, lit above the dark ones hidden inside it: the
// room lost 1.7% (balance 0.983); sending the mean scaled to the samples
// the link's rays saw (solver/exposed_radiosity.h) 0.6% (0.994; absorbed
// 0.974 -> 0.985, on backs 0.009). The shooting solver's twin
// (solver/exposed_unshot.h): 0.975 -> 0.986 (absorbed 0.966 -> 0.976).
TEST(EnergyTest, AFurnishedRoomLosesLittleOfItsLight) {
  const Scene scene = FurnishedRoom();
  ASSERT_GT(scene.polygon_count(), 0u);
  for (Algorithm algorithm : {Algorithm::kHrc, Algorithm::kShoot}) {
    SCOPED_TRACE(algorithm == Algorithm::kHrc ? "standard" : "shooting");
    SolveStats stats;
    const std::unique_ptr<Solution> solution = SolveAtTheDefaults(scene, algorithm, stats);
    ASSERT_NE(solution, nullptr);
    const Power p = Balance(scene, *solution);
    const Leaving l = LeavingPower(scene, *solution, 64);
    const double balance = (p.absorbed[1] + l.escaped[1] + l.on_backs[1]) / p.emitted[1];
    std::printf("furnished room, %s: absorbed %.4f, on backs %.4f, escaped %.4f, balance %.4f\n",
                algorithm == Algorithm::kHrc ? "standard" : "shooting", p.absorbed[1] / p.emitted[1],
                l.on_backs[1] / p.emitted[1], l.escaped[1] / p.emitted[1], balance);
    // The shooting solver, sending the mean: 0.975; scaled, 0.986 (what it
    // still loses is not in the clusters' links: bench/gather_check).
    EXPECT_GT(balance, algorithm == Algorithm::kHrc ? 0.99 : 0.98);
    EXPECT_LT(balance, 1.005);
  }
}

TEST(TransferTest, SurfaceLinksAreReciprocal) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  auto vis = Visibility::Build(scene);
  ASSERT_TRUE(vis.ok());
  HrcSolver solver(scene, **vis, SolverOptions{});
  for (int i = 0; i < 2; ++i) solver.Refine(), solver.Gather(), solver.PushPull();
  TransferOptions no_occlusion;
  no_occlusion.visibility_samples = 0;
  TransferEvaluator evaluator(solver.hierarchy(), nullptr, no_occlusion);
  const Hierarchy& h = solver.hierarchy();
  int checked = 0;
  for (size_t i = 0; i < solver.links().size() && checked < 300; i += 37) {
    const Link& l = solver.links()[i];
    if (l.a.is_cluster() || l.b.is_cluster()) continue;
    // The kernel integrated from each side separately: the links themselves
    // are reciprocal by construction, the form factors only to quadrature.
    const double forward = static_cast<double>(h.NodeArea(l.a) * evaluator.Evaluate(l.a, l.b).coefficient);
    const double backward = static_cast<double>(h.NodeArea(l.b) * evaluator.Evaluate(l.b, l.a).coefficient);
    EXPECT_NEAR(forward, backward, 0.02 * std::max(forward, backward)) << "link " << i;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(StatsTest, MemoryFiguresMatchAnIndependentCountAndStayBelowPeakRss) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolveStats s;
  auto solution = Solve(scene, SolverOptions{}, &s);
  ASSERT_TRUE(solution.ok());
  // Links: 20 bytes each (a Jacobi gather without the leaf correction
  // keeps no arrival index), at most the growth slack on top.
  EXPECT_GE(s.mem_links_bytes, s.links * sizeof(Link));
  EXPECT_LE(s.mem_links_bytes, 2 * s.links * sizeof(Link) + 64);
  // Elements: radiosity + irradiance each, and a node record and an area
  // (an input polygon: its first child and area, 8 bytes).
  const uint64_t subdivided = s.elements - scene.polygon_count();
  const uint64_t lower = s.elements * 2 * sizeof(glm::vec3) + scene.polygon_count() * 8 +
                         subdivided * (sizeof(ElementNode) + sizeof(float));
  EXPECT_GE(s.mem_hierarchy_bytes, lower);
  EXPECT_LE(s.mem_hierarchy_bytes, 2 * lower + 4096);
  // The input polygons' own records within it: first child, area, B, H,
  // correction.
  EXPECT_EQ(s.mem_polygons_bytes, scene.polygon_count() * 36u);
  EXPECT_LT(s.mem_polygons_bytes, s.mem_hierarchy_bytes);
  EXPECT_EQ(s.mem_total_bytes, s.mem_init_bytes + s.mem_clusters_bytes + s.mem_hierarchy_bytes + s.mem_links_bytes +
                                   s.mem_visibility_bytes);
  EXPECT_LT(s.mem_total_bytes, s.peak_rss_bytes);
  // A refinement pass holds at least the final links twice (old and new arrays).
  EXPECT_GE(s.mem_refine_peak_bytes, s.links * sizeof(Link));
  EXPECT_LT(s.mem_refine_peak_bytes, s.peak_rss_bytes);
  size_t leaves = 0;
  (*solution)->ForEachLeaf([&](const LeafPatch&) { ++leaves; });
  EXPECT_LE(leaves, s.elements);
  EXPECT_EQ((s.elements - scene.polygon_count()) % 4, 0u);  // subdivision adds four at a time
  EXPECT_GT(s.rays, 0u);
}

// The shooting solver's input polygons cost an element (first child and
// area) and a texture root (child, area, B, U, U') each; the rest of its
// hierarchy is at least the texture nodes below the roots.
TEST(StatsTest, ShootingPolygonRecordsArePartOfItsHierarchy) {
  Scene scene = MakeCornellBox();
  SolverOptions options;
  options.algorithm = Algorithm::kShoot;
  SolveStats s;
  ASSERT_TRUE(Solve(scene, options, &s).ok());
  EXPECT_EQ(s.mem_polygons_bytes, scene.polygon_count() * (8u + 44u));
  EXPECT_GE(s.mem_hierarchy_bytes, s.mem_polygons_bytes + (s.texture_nodes - scene.polygon_count()) * 44u);
  EXPECT_GT(s.texture_nodes, scene.polygon_count());
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// Two-sided surfaces (MGF's default): the Cornell box with every surface
// but the light doubled by its back-to-back twin. The twins face the
// outside and the blocks' insides, which no light reaches, so both solvers
// give the one-sided box's radiosity on the front faces, within 2% of the
// brightest, and next to nothing on the twins, with at most 1.25x its
// links on the paper's refinement rule (twin pairs exchange nothing:
// FormFactorTest.CoplanarPairsExchangeNothingAtOnce). The twins inside a
// block get a little from the floor's leaves that reach under it: their
// radiosity is one value over the leaf, its buried part's too, and the rays
// from there to a block's inside are unblocked. Since a link's visibility
// follows the kernel (rays drawn by solid angle), which weighs those near
// pairs as they are, the twins hold 1.02% (standard) and 0.89% (shooting)
// of the front faces' power, against 0.90% and 0.79% before; 1.5% bounds it.
TEST(EnergyTest, TwoSidedSurfacesGiveTheOneSidedRadiosity) {
  const Scene one = MakeCornellBox(), two = MakeTwoSided(MakeCornellBox());
  ASSERT_EQ(two.polygon_count(), 2 * one.polygon_count() - 1);  // the light stays one-sided
  for (Algorithm algorithm : {Algorithm::kHrc, Algorithm::kShoot}) {
    SolverOptions options;
    options.algorithm = algorithm;
    SolveStats s1, s2;
    auto a = Solve(one, options, &s1), b = Solve(two, options, &s2);
    ASSERT_TRUE(a.ok() && b.ok());
    ExpectSane(**b);
    float b_max = 0.f;
    (*a)->ForEachLeaf([&](const LeafPatch& l) { b_max = std::max(b_max, l.radiosity.x); });
    double worst = 0.0;
    uint32_t q = 0;  // polygon p's index in the two-sided scene
    for (uint32_t p = 0; p < one.polygon_count(); ++p) {
      for (float u : {0.25f, 0.5f, 0.75f}) {
        const glm::vec3 x = (*a)->RadiosityAt(p, u, 0.5f), y = (*b)->RadiosityAt(q, u, 0.5f);
        worst = std::max(worst, static_cast<double>(std::abs(x.x - y.x) / b_max));
      }
      q += one.MaterialOf(p).IsEmitter() ? 1 : 2;
    }
    // Power on the twins (odd ids after the light's pair, see MakeTwoSided)
    // against the front faces'.
    double front = 0.0, twins = 0.0;
    std::vector<bool> is_twin(two.polygon_count(), false);
    for (uint32_t p = 0, i = 0; p < one.polygon_count(); ++p, ++i)
      if (!one.MaterialOf(p).IsEmitter()) is_twin[++i] = true;
    (*b)->ForEachLeaf([&](const LeafPatch& l) {
      (is_twin[l.polygon] ? twins : front) += static_cast<double>(l.area * l.radiosity.x);
    });
    EXPECT_LT(twins, 0.015 * front) << "algorithm " << static_cast<int>(algorithm);
    EXPECT_LT(worst, 0.02) << "algorithm " << static_cast<int>(algorithm);
    // The default rule refines each link against its smallest common
    // cluster, and the twins make the cluster tree twice as deep: 1.35x
    // the links (standard), 1.6x (shooting). On the paper's rule, where
    // only the twin pairs could add links, 1.25x at most.
    EXPECT_LE(s2.links, s1.links * 17 / 10) << "algorithm " << static_cast<int>(algorithm);
    SolverOptions paper = options;
    paper.local_epsilon = false;
    paper.epsilon = 1e-4;
    SolveStats p1, p2;
    ASSERT_TRUE(Solve(one, paper, &p1).ok() && Solve(two, paper, &p2).ok());
    EXPECT_LE(p2.links, p1.links + p1.links / 4) << "algorithm " << static_cast<int>(algorithm);
    std::printf("%s: one-sided %llu links, two-sided %llu; largest difference %.4f of the brightest; "
                "twins hold %.4f of the front faces' power\n",
                algorithm == Algorithm::kHrc ? "hrc" : "shoot", static_cast<unsigned long long>(s1.links),
                static_cast<unsigned long long>(s2.links), worst, twins / front);
  }
}

// Two furnished rooms of the halls, closed but for the door between them:
// what they absorb against what their lamps emit, at the defaults. The
// clusters' centre-to-centre kernel takes less light than passes between
// neighbouring clusters (the mean of 1/r^2 over their contents is larger
// than 1/d^2 at their centres). Trusted down to bounding spheres merely
// apart, the rooms absorbed 0.955 (standard) and 0.946 (shooting) of the
// emitted light (green); refined below 1.5 times the radii's sum, 0.961 and
// 0.955. With the visibility samples of clusters weighted by their own
// surfaces' cosines, and in the standard solver the clusters' light sent
// by their projected area towards the other end (a floor's cluster sent
// half of A/4 behind it): 0.971 and 0.958. What is still lost is issue
// 15's: the halls lose more.
TEST(EnergyTest, FurnishedRoomsAbsorbWhatTheirLampsEmit) {
  SceneCollector collector;
  HallParams params;
  params.rooms_x = 2;
  params.rooms_z = 1;
  ASSERT_TRUE(GenerateHall(params, collector).ok());
  Scene scene = collector.scene();
  ASSERT_TRUE(ValidateScene(scene, "rooms").ok());
  for (Algorithm algorithm : {Algorithm::kHrc, Algorithm::kShoot}) {
    SolveStats stats;
    const std::unique_ptr<Solution> solution = SolveAtTheDefaults(scene, algorithm, stats);
    ASSERT_NE(solution, nullptr);
    const Power p = Balance(scene, *solution);
    std::printf("%s: absorbed / emitted %.4f %.4f %.4f, %llu links\n", algorithm == Algorithm::kHrc ? "standard" : "shooting",
                p.absorbed[0] / p.emitted[0], p.absorbed[1] / p.emitted[1], p.absorbed[2] / p.emitted[2],
                static_cast<unsigned long long>(stats.links));
    EXPECT_GT(p.absorbed[1] / p.emitted[1], algorithm == Algorithm::kHrc ? 0.968 : 0.950);
    // --stats' figure is the same sum, the channels together.
    EXPECT_NEAR(stats.absorbed_fraction,
                (p.absorbed[0] + p.absorbed[1] + p.absorbed[2]) / (p.emitted[0] + p.emitted[1] + p.emitted[2]), 1e-6);
    EXPECT_LT(p.absorbed[1] / p.emitted[1], 1.005);
  }
}

}  // namespace
}  // namespace hrad
