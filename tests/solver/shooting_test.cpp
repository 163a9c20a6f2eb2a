// The memory-controlled shooting solver: agreement with the standard solver
// and the reference, the link hierarchy's invariants, texture replacement,
// and the memory budget.
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "hrad/solver.h"
#include "reference/error_measures.h"
#include "reference/path_tracer.h"
#include "reference/reference_points.h"
#include "geometry/polygon.h"
#include "hierarchy/cluster_sample_cache.h"
#include "scene/mesh_builder.h"
#include "scene/procedural.h"
#include "furnished_room.h"
#include "solver/shooting_solver.h"
#include "solver/solver_common.h"
#include "solver/transfer_pages.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

SolverOptions Shoot() {
  SolverOptions o;
  o.algorithm = Algorithm::kShoot;
  return o;
}

double PolygonArea(const Scene& scene, uint32_t p) {
  const auto c = scene.Corners(p);
  return geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(scene.VertexCount(p))));
}

// Area-averaged radiosity per input polygon.
std::vector<glm::dvec3> PolygonMeans(const Scene& scene, const Solution& solution) {
  std::vector<glm::dvec3> power(scene.polygon_count(), glm::dvec3(0.0));
  std::vector<double> area(scene.polygon_count(), 0.0);
  solution.ForEachLeaf([&](const LeafPatch& p) {
    power[p.polygon] += glm::dvec3(p.radiosity) * static_cast<double>(p.area);
    area[p.polygon] += static_cast<double>(p.area);
  });
  for (size_t i = 0; i < power.size(); ++i) power[i] /= area[i];
  return power;
}

TEST(ShootingTest, FurnaceAgreesWithStandardSolverAndClosedForm) {
  Scene scene = MakeFurnace(0.5f, 1.f);
  ASSERT_TRUE(ValidateScene(scene, "furnace").ok());
  SolverOptions standard;
  standard.tolerance = 1e-5;
  SolverOptions shoot = Shoot();
  shoot.tolerance = 1e-5;
  SolveStats s1, s2;
  auto a = Solve(scene, standard, &s1);
  auto b = Solve(scene, shoot, &s2);
  ASSERT_TRUE(a.ok() && b.ok());
  const auto ma = PolygonMeans(scene, **a), mb = PolygonMeans(scene, **b);
  size_t leaves = 0;
  (*b)->ForEachLeaf([&](const LeafPatch&) { ++leaves; });
  EXPECT_GT(leaves, 6u);  // the faces were subdivided
  for (size_t p = 0; p < scene.polygon_count(); ++p)
    for (int ch = 0; ch < 3; ++ch) {
      EXPECT_NEAR(mb[p][ch] / ma[p][ch], 1.0, 0.005) << "polygon " << p;
      EXPECT_NEAR(mb[p][ch], 2.0, 0.01) << "polygon " << p;
    }
  std::printf("furnace R=0.5: standard %.5f, shooting %.5f (polygon 0), %zu texture leaves, %d iterations\n",
              ma[0].x, mb[0].x, leaves, s2.iterations);
}

// A link whose ends overlap is refined blind the first time; then its
// coefficient, measured from its children, decides, and the weaker later
// shots gather it whole, spreading its power over the receiving cluster's
// surfaces alike. A closed furnace of 4 x 4 quads a face (clusters that
// touch) at rho = 0.8 (most of the light in the later shots) must still
// agree with the standard solver, which never gathers such a link: both
// are 2.4% above B = E / (1 - rho) from the clusters' isotropic model, and
// agree to 0.1% in power, 0.9% at the worst polygon. Those gathers
// delivering none of their power put the shooting solver 1.6% below the
// standard one; 20% less or more, 0.35% below or 0.6% above and a polygon
// 1.2% or 1.5% off; four times it, 380% above.
//
// Both on the paper's refinement rule (local_epsilon off), which these
// figures were measured with: with the default local rule the two solvers
// measure a neighbourhood's power differently (radiosity against this
// shot's unshot), refine the touching clusters differently, and agree to
// 2.4% at the worst polygon here.
TEST(ShootingTest, MeasuredOverlapsGatherTheirChildrensPower) {
  Scene scene = MakeFurnace(0.8f, 1.f, 4);
  ASSERT_TRUE(ValidateScene(scene, "furnace").ok());
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  SolverOptions standard;
  standard.tolerance = 1e-5;
  standard.local_epsilon = false;
  standard.epsilon = 1e-4;
  SolveStats unused;
  auto a = Solve(scene, standard, &unused);
  ASSERT_TRUE(a.ok());
  const auto ma = PolygonMeans(scene, **a);
  SolverOptions o = Shoot();
  o.tolerance = 1e-5;
  o.local_epsilon = false;
  o.epsilon = 1e-4;
  ShootingSolver solver(scene, **visibility, o);
  SolveStats stats;
  ASSERT_TRUE(solver.Run(stats, {}).ok());
  EXPECT_TRUE(stats.converged);
  EXPECT_GT(solver.overlap_gathers(), 1000u);
  double worst = 0.0, power = 0.0, power_standard = 0.0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    const double area = PolygonArea(scene, p);
    for (int ch = 0; ch < 3; ++ch) {
      const double b = static_cast<double>(solver.textures().radiosity(RadiosityTextures::Root(p))[ch]);
      EXPECT_NEAR(b / ma[p][ch], 1.0, 0.012) << "polygon " << p;
      EXPECT_NEAR(b / 5.0, 1.0, 0.05) << "polygon " << p;
      worst = std::max(worst, std::abs(b / ma[p][ch] - 1.0));
      power += area * b, power_standard += area * ma[p][ch];
    }
  }
  EXPECT_NEAR(power / power_standard, 1.0, 0.003);
  std::printf("furnace 4x4 R=0.8: %llu overlap gathers, power %.4f of the standard solver's, worst polygon %.4f off\n",
              static_cast<unsigned long long>(solver.overlap_gathers()), power / power_standard, worst);
}

// The Cornell box against a small path-traced reference: the two solvers
// differ by less than the standard solver's own error.
TEST(ShootingTest, CornellBoxAgreesWithinStandardSolversError) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolveStats s1, s2;
  auto standard = Solve(scene, SolverOptions{}, &s1);
  auto shoot = Solve(scene, Shoot(), &s2);
  ASSERT_TRUE(standard.ok() && shoot.ok());
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  const auto samples = StratifiedReferencePoints(scene, 300, 7);
  std::vector<ReferencePoint> at;
  for (const auto& s : samples) at.push_back(s.at);
  ReferenceOptions ro;
  ro.paths_per_point = 4096;
  const auto ref = EstimateRadiosityBatch(scene, **visibility, at, ro);
  std::vector<ComparedPoint> vs_standard, vs_shoot;
  for (size_t i = 0; i < samples.size(); ++i) {
    const glm::vec3 b1 = (*standard)->RadiosityAtPoint(at[i].polygon, at[i].point);
    const glm::vec3 b2 = (*shoot)->RadiosityAtPoint(at[i].polygon, at[i].point);
    vs_standard.push_back({b1, ref[i].mean, ref[i].standard_error, samples[i].area});
    vs_shoot.push_back({b2, ref[i].mean, ref[i].standard_error, samples[i].area});
  }
  const ErrorReport e1 = MeasureError(vs_standard), e2 = MeasureError(vs_shoot);
  // Where both solve the same thing: per polygon, the area-averaged
  // radiosity (point by point, two piecewise-constant solutions on
  // different subdivisions differ by their discretisation, which is what
  // the reference measures).
  const auto m1 = PolygonMeans(scene, **standard), m2 = PolygonMeans(scene, **shoot);
  std::vector<ComparedPoint> between;
  for (size_t p = 0; p < m1.size(); ++p) {
    const auto c = scene.Corners(p);
    between.push_back({glm::vec3(m2[p]), glm::vec3(m1[p]), glm::vec3(0.f),
                       static_cast<float>(geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(scene.VertexCount(p)))))});
  }
  const ErrorReport d = MeasureError(between);
  std::printf("Cornell: standard RMS %.4f (mean %+.4f, %llu links), shooting RMS %.4f (mean %+.4f, %llu links), "
              "polygon means between them %.4f, reference noise %.4f\n",
              e1.rms_error, e1.mean_error, static_cast<unsigned long long>(s1.links), e2.rms_error, e2.mean_error,
              static_cast<unsigned long long>(s2.links), d.rms_error, e1.reference_noise);
  EXPECT_LT(d.rms_error, e1.rms_error);
  EXPECT_LT(std::abs(e2.mean_error), 0.03);
  EXPECT_LT(e2.rms_error, 1.2 * e1.rms_error);
  EXPECT_LT(s2.links, s1.links / 10);  // the point of it
}

TEST(ShootingTest, LinkHierarchyInvariantsHoldAfterEveryIteration) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  for (uint64_t budget : {uint64_t{0}, uint64_t{350'000}}) {
    SolverOptions o = Shoot();
    o.memory_budget_bytes = budget;
    ShootingSolver solver(scene, **visibility, o);
    size_t most = 0;
    for (int it = 1; it <= 8; ++it) {
      solver.Iterate();
      EXPECT_EQ(solver.CheckLinkHierarchy(), "") << "iteration " << it << " budget " << budget;
      if (it == 1) {
        EXPECT_EQ(solver.links().live(), 1u);  // the first shot is from the sources: nothing stored
      }
      most = std::max(most, solver.links().live());
      // No element is left that no link refers to (texture replacement).
      for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
        const ElementNode& el = solver.hierarchy().element(p);
        if (el.first_child == kNoChild) continue;
        bool referenced = false;
        for (uint32_t id = 0; id < solver.links().slot_count(); ++id) {
          if (solver.links().is_free(id)) continue;
          const HierLink& l = solver.links()[id];
          for (NodeId n : {l.receiver, l.emitter})
            if (!n.is_cluster() && n.index() >= scene.polygon_count() &&
                solver.hierarchy().element(n.index()).polygon == p)
              referenced = true;
        }
        EXPECT_TRUE(referenced) << "polygon " << p << " keeps a subdivision that no link uses";
      }
    }
    EXPECT_GT(most, 20u);  // links were stored, passive and active
  }
}

// A link with a cluster emitter sends by the samples its own rays saw
// there (solver/exposed_unshot.h), however its transfer was found: evaluated,
// from the transfer cache or its reverse, with its visibility deferred or
// not. Each stored link whose transfer is its evaluation's keeps the
// evaluation's mask, in core and under a budget (the cache in use).
TEST(ShootingTest, ALinkKeepsTheSamplesItsRaysSawAtItsClusterEmitter) {
  const Scene scene = FurnishedRoom();
  ASSERT_GT(scene.polygon_count(), 0u);
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  for (uint64_t budget : {uint64_t{0}, uint64_t{3} << 20}) {
    SCOPED_TRACE(budget);
    SolverOptions o = Shoot();
    o.memory_budget_bytes = budget;
    ShootingSolver solver(scene, **visibility, o);
    for (int it = 0; it < 3; ++it) solver.Iterate();
    const TransferEvaluator evaluator(solver.hierarchy(), visibility->get(), MakeTransferOptions(o));
    int forward = 0, reversed = 0, partial = 0;
    for (uint32_t id = 0; id < solver.links().slot_count(); ++id) {
      if (solver.links().is_free(id)) continue;
      const HierLink& l = solver.links()[id];
      if (l.is_self() || !l.emitter.is_cluster() || l.first_child != kNoLink || !(l.visibility > 0.f) ||
          l.visibility > 1.f)
        continue;
      const uint8_t seen = solver.emitter_seen(id);
      const Transfer f = evaluator.Evaluate(l.receiver, l.emitter);
      if (f.visibility == l.visibility && f.unoccluded == l.unoccluded) {
        EXPECT_EQ(seen, f.emitter_seen) << "link " << id;
        ++forward;
      } else {
        const Transfer r = evaluator.Evaluate(l.emitter, l.receiver);
        if (r.visibility != l.visibility ||
            ReverseCoefficient(solver.hierarchy(), r.unoccluded, l.emitter, l.receiver) != l.unoccluded)
          continue;  // measured from its children
        EXPECT_EQ(seen, r.receiver_seen) << "link " << id << ", its reverse's";
        ++reversed;
      }
      if (seen != 0 && seen != 0xFF) ++partial;
    }
    std::printf("budget %llu: %d links as evaluated, %d as their reverses, %d saw part of their emitter\n",
                static_cast<unsigned long long>(budget), forward, reversed, partial);
    EXPECT_GT(forward, 50);
    EXPECT_GT(partial, 10);
  }
}

// Texture replacement changes where values live, not what they are: the
// same solve keeping every subdivision gives the same radiosity, leaf by
// leaf, to float precision.
TEST(ShootingTest, TextureReplacementGivesTheSubdividedSolution) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions replace = Shoot(), keep = Shoot();
  keep.texture_replacement = false;
  SolveStats s1, s2;
  auto a = Solve(scene, replace, &s1);
  auto b = Solve(scene, keep, &s2);
  ASSERT_TRUE(a.ok() && b.ok());
  std::map<std::tuple<uint32_t, float, float, float>, glm::vec3> leaves;
  (*b)->ForEachLeaf([&](const LeafPatch& p) {
    leaves[{p.polygon, p.params[0].x, p.params[0].y, p.params[1].x}] = p.radiosity;
  });
  size_t n = 0;
  double worst = 0.0;
  (*a)->ForEachLeaf([&](const LeafPatch& p) {
    auto it = leaves.find({p.polygon, p.params[0].x, p.params[0].y, p.params[1].x});
    ASSERT_NE(it, leaves.end()) << "a leaf of polygon " << p.polygon << " is missing from the subdivided solve";
    for (int ch = 0; ch < 3; ++ch)
      worst = std::max(worst, std::abs(static_cast<double>(p.radiosity[ch] - it->second[ch])) /
                                  std::max(1e-6, static_cast<double>(it->second[ch])));
    ++n;
  });
  EXPECT_EQ(n, leaves.size());
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(s1.iterations, s2.iterations);
  // And it did replace: far fewer elements are left.
  EXPECT_LT(s1.elements * 2, s2.elements);
  std::printf("texture replacement: %zu leaves, worst relative difference %.2e, elements %llu vs %llu kept\n", n,
              worst, static_cast<unsigned long long>(s1.elements), static_cast<unsigned long long>(s2.elements));
}

TEST(ShootingTest, ResidentMemoryStaysWithinTheBudget) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions unlimited = Shoot();
  unlimited.memory_budget_bytes = 1ull << 30;  // a budget that never binds, same cache share of it
  SolveStats free_run;
  ASSERT_TRUE(Solve(scene, unlimited, &free_run).ok());
  EXPECT_EQ(free_run.cutoff_depth, -1);
  for (uint64_t budget : {uint64_t{400'000}, uint64_t{200'000}}) {
    SolverOptions o = Shoot();
    o.memory_budget_bytes = budget;
    SolveStats s;
    auto solution = Solve(scene, o, &s);
    ASSERT_TRUE(solution.ok());
    std::printf("budget %llu bytes: resident peak %llu (%.2f of it), links %llu, cut-off depth %d, %d iterations\n",
                static_cast<unsigned long long>(budget), static_cast<unsigned long long>(s.mem_resident_peak_bytes),
                static_cast<double>(s.mem_resident_peak_bytes) / static_cast<double>(budget),
                static_cast<unsigned long long>(s.links), s.cutoff_depth, s.iterations);
    EXPECT_LE(static_cast<double>(s.mem_resident_peak_bytes), 1.1 * static_cast<double>(budget));
    EXPECT_GE(s.cutoff_depth, 0);  // the cut-off was used
    EXPECT_TRUE(s.converged);
    // Still the scene's light: polygon means near the unbudgeted ones.
    const auto m = PolygonMeans(scene, **solution);
    SolveStats unused;
    auto reference = Solve(scene, unlimited, &unused);
    const auto r = PolygonMeans(scene, **reference);
    double total = 0.0, total_ref = 0.0;
    for (size_t p = 0; p < m.size(); ++p) total += m[p].y, total_ref += r[p].y;
    EXPECT_NEAR(total / total_ref, 1.0, 0.1);
  }
}

// A closed 4 m room whose six faces are each an n x n grid of quads facing
// in, with a 1 m light in the ceiling's middle: many polygons, so that the
// clusters are a large part of a small budget.
Scene MakeGriddedRoom(int n) {
  Scene s;
  const uint32_t white = s.AddMaterial({"white", glm::vec3(0.6f), glm::vec3(0.f)});
  const uint32_t light = s.AddMaterial({"light", glm::vec3(0.f), glm::vec3(20.f)});
  const glm::vec3 centre(2.f);
  // Face: origin o, edges u and v (4 m each), split n x n.
  auto face = [&](glm::vec3 o, glm::vec3 u, glm::vec3 v) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const float a0 = static_cast<float>(i) / static_cast<float>(n), a1 = static_cast<float>(i + 1) / static_cast<float>(n);
        const float b0 = static_cast<float>(j) / static_cast<float>(n), b1 = static_cast<float>(j + 1) / static_cast<float>(n);
        glm::vec3 p0 = o + a0 * u + b0 * v, p1 = o + a1 * u + b0 * v, p2 = o + a1 * u + b1 * v, p3 = o + a0 * u + b1 * v;
        if (glm::dot(glm::cross(p1 - p0, p2 - p0), centre - p0) < 0.f) std::swap(p1, p3);
        s.AddQuad(s.AddVertex(p0), s.AddVertex(p1), s.AddVertex(p2), s.AddVertex(p3), white);
      }
  };
  const glm::vec3 x(4.f, 0.f, 0.f), y(0.f, 4.f, 0.f), z(0.f, 0.f, 4.f);
  face(glm::vec3(0.f), x, z);  // floor
  face(y, x, z);               // ceiling
  face(glm::vec3(0.f), x, y);
  face(z, x, y);
  face(glm::vec3(0.f), z, y);
  face(x, z, y);
  // The light just below the ceiling, facing down.
  s.AddQuad(s.AddVertex({1.5f, 3.99f, 1.5f}), s.AddVertex({2.5f, 3.99f, 1.5f}), s.AddVertex({2.5f, 3.99f, 2.5f}),
            s.AddVertex({1.5f, 3.99f, 2.5f}), light);
  return s;
}

// --memory caps the clusters too: where they are a sixth of the budget, the
// links, elements and textures get what they leave, and the whole resident
// peak (clusters included) stays within 1.1x the budget (1.08x when
// written). Counting the clusters beside the budget instead would let the
// pools fill it, and the peak would reach about 1.25x.
TEST(ShootingTest, TheBudgetHoldsTheClustersToo) {
  Scene scene = MakeGriddedRoom(24);  // 3,457 polygons
  ASSERT_TRUE(ValidateScene(scene, "gridded room").ok());
  SolveStats free_run;
  SolverOptions o = Shoot();
  o.max_iterations = 4;
  ASSERT_TRUE(Solve(scene, o, &free_run).ok());
  const uint64_t clusters = free_run.mem_clusters_bytes;
  ASSERT_GT(clusters, 3457u * 16u);
  o.memory_budget_bytes = 6 * clusters;
  SolveStats s;
  auto solution = Solve(scene, o, &s);
  ASSERT_TRUE(solution.ok()) << solution.status().message();
  std::printf("clusters %llu bytes, budget %llu, resident peak %llu (%.2f of it), unbudgeted links %llu, budgeted %llu\n",
              static_cast<unsigned long long>(clusters), static_cast<unsigned long long>(o.memory_budget_bytes),
              static_cast<unsigned long long>(s.mem_resident_peak_bytes),
              static_cast<double>(s.mem_resident_peak_bytes) / static_cast<double>(o.memory_budget_bytes),
              static_cast<unsigned long long>(free_run.links), static_cast<unsigned long long>(s.links));
  EXPECT_GE(s.mem_resident_peak_bytes, clusters);
  EXPECT_LE(static_cast<double>(s.mem_resident_peak_bytes), 1.1 * static_cast<double>(o.memory_budget_bytes));
  // The budget bound: the unbudgeted solve's pools alone are past what the
  // clusters leave of it.
  EXPECT_GT(free_run.mem_links_bytes + free_run.mem_hierarchy_bytes, o.memory_budget_bytes - clusters);
  // The solver's own view: the pools get the budget less the fixed part,
  Expected<std::unique_ptr<Visibility>> vis = Visibility::Build(scene);
  ASSERT_TRUE(vis.ok());
  ShootingSolver solver(scene, **vis, o);
  EXPECT_GE(solver.FixedBytes(), clusters);
  // The same clusters, and under the budget the clusters' sample cache with
  // them and a smaller table of their exposed values (a slot a cluster in core).
  const size_t nc = solver.hierarchy().cluster_count();
  const uint32_t sample_slots = ClusterSampleCache::TotalSlots(nc, o.memory_budget_bytes);
  EXPECT_GT(sample_slots, 0u);
  const size_t exposed_slots = ExposedUnshot::SlotsFor(nc, o.memory_budget_bytes);
  EXPECT_LT(exposed_slots, nc);
  EXPECT_EQ(s.mem_clusters_bytes, clusters - nc * ExposedUnshot::kSlotBytes + exposed_slots * ExposedUnshot::kSlotBytes +
                                      sample_slots * ClusterSampleCache::SlotBytes());
  // less the link branches' log's share of them (on by default).
  const size_t pools = o.memory_budget_bytes - solver.FixedBytes();
  EXPECT_EQ(solver.paging_reserve_bytes(), TransferPages::ReservedBytes(pools));
  EXPECT_GT(solver.paging_reserve_bytes(), 0u);
  EXPECT_EQ(solver.budget_bytes(), pools - solver.paging_reserve_bytes());
}

// A long room (8 x 3 x 8 m) lit from the ceiling, with a 4 x 4 grid of
// 0.3 m cubes on its floor and a camera at one end looking down it: the far
// cubes are a few hundred pixels, the near ones tens of thousands.
Scene MakeRoomOfCubes() {
  Scene s;
  const uint32_t white = s.AddMaterial({"white", glm::vec3(0.7f), glm::vec3(0.f)});
  const uint32_t red = s.AddMaterial({"red", glm::vec3(0.6f, 0.1f, 0.1f), glm::vec3(0.f)});
  const uint32_t light = s.AddMaterial({"light", glm::vec3(0.f), glm::vec3(40.f)});
  const glm::vec3 centre(4.f, 1.5f, 4.f);
  // A quad facing the room's centre.
  auto inward = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, uint32_t m) {
    if (glm::dot(glm::cross(b - a, c - a), centre - a) < 0.f) std::swap(b, d);
    s.AddQuad(s.AddVertex(a), s.AddVertex(b), s.AddVertex(c), s.AddVertex(d), m);
  };
  const float X = 8.f, Y = 3.f, Z = 8.f;
  inward({0, 0, 0}, {X, 0, 0}, {X, 0, Z}, {0, 0, Z}, white);  // floor
  inward({0, Y, 0}, {X, Y, 0}, {X, Y, Z}, {0, Y, Z}, white);  // ceiling
  inward({0, 0, 0}, {0, Y, 0}, {0, Y, Z}, {0, 0, Z}, red);
  inward({X, 0, 0}, {X, Y, 0}, {X, Y, Z}, {X, 0, Z}, white);
  inward({0, 0, 0}, {X, 0, 0}, {X, Y, 0}, {0, Y, 0}, white);
  inward({0, 0, Z}, {X, 0, Z}, {X, Y, Z}, {0, Y, Z}, white);
  inward({3.5f, Y - 0.01f, 3.5f}, {4.5f, Y - 0.01f, 3.5f}, {4.5f, Y - 0.01f, 4.5f}, {3.5f, Y - 0.01f, 4.5f}, light);
  MeshBuilder mb(s);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const glm::dvec3 lo(1.0 + 2.0 * i, 0.0, 1.0 + 2.0 * j);
      mb.Box(lo, lo + glm::dvec3(0.3), (i + j) % 2 ? white : red, kBoxBottom);
    }
  Camera cam;
  cam.eye = {4.f, 1.5f, 0.2f};
  cam.target = {4.f, 1.2f, 8.f};
  cam.yfov = 1.f;
  s.cameras.push_back(cam);
  return s;
}

// Cluster simplification (section 5.3): a view that simplifies nothing
// changes nothing; one that simplifies the far cubes keeps the link
// hierarchy's invariants, shows each simplified cluster's radiosity on its
// polygons, frees their textures and keeps the room's light.
TEST(ShootingTest, ClusterSimplificationForAView) {
  Scene scene = MakeRoomOfCubes();
  ASSERT_TRUE(ValidateScene(scene, "room").ok());
  SolverOptions plain = Shoot();
  plain.epsilon = 4e-5;  // fine enough that the cubes are subdivided
  SolveStats s0;
  auto base = Solve(scene, plain, &s0);
  ASSERT_TRUE(base.ok());
  const auto m0 = PolygonMeans(scene, **base);

  SolverOptions none = plain;
  none.simplify_view = scene.cameras[0];
  none.simplify_pixels = 1e-9;
  SolveStats s1;
  auto same = Solve(scene, none, &s1);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(s1.simplified_clusters, 0u);
  const auto m1 = PolygonMeans(scene, **same);
  for (size_t p = 0; p < m0.size(); ++p) EXPECT_EQ(m0[p], m1[p]) << "polygon " << p;

  SolverOptions view = plain;
  view.simplify_view = scene.cameras[0];
  view.simplify_pixels = 10000;
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  ShootingSolver solver(scene, **visibility, view);
  std::vector<uint32_t> subdivided_before;  // polygons with a texture finer than the polygon, after iteration 1
  for (int it = 1; it <= 6; ++it) {
    solver.Iterate();
    EXPECT_EQ(solver.CheckLinkHierarchy(), "") << "iteration " << it;
    if (it == 1)
      for (uint32_t p = 0; p < scene.polygon_count(); ++p)
        if (!solver.textures().IsLeaf(RadiosityTextures::Root(p))) subdivided_before.push_back(p);
  }
  EXPECT_GT(solver.simplified_clusters(), 0u);
  EXPECT_LT(solver.simplified_polygons(), scene.polygon_count() / 2);  // the walls and nearest cubes stay
  std::vector<SimplifiedCluster> boxes;
  std::vector<uint32_t> polygon_cluster;
  solver.SimplifiedOutput(boxes, polygon_cluster);
  ASSERT_EQ(boxes.size(), solver.simplified_clusters());
  // Each box is small in the view (its bounding sphere, computed here from
  // the box), and the polygons it holds lost their textures.
  const Camera& cam = scene.cameras[0];
  const double f = view.simplify_height / (2.0 * std::tan(0.5 * static_cast<double>(cam.yfov)));
  for (const SimplifiedCluster& b : boxes) {
    const double r = 0.5 * static_cast<double>(glm::length(b.hi - b.lo));
    const double d = static_cast<double>(glm::length(0.5f * (b.lo + b.hi) - cam.eye));
    const double radius = f * r / std::sqrt(d * d - r * r);
    EXPECT_LT(M_PI * radius * radius, view.simplify_pixels);
  }
  size_t inside = 0, pruned = 0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    if (polygon_cluster[p] == kNoChild) continue;
    ++inside;
    EXPECT_FALSE(scene.MaterialOf(p).IsEmitter());
    EXPECT_TRUE(solver.textures().IsLeaf(RadiosityTextures::Root(p))) << "polygon " << p << " keeps its texture";
    EXPECT_TRUE(solver.hierarchy().IsLeaf(p)) << "polygon " << p << " keeps its subdivision";
    pruned += std::count(subdivided_before.begin(), subdivided_before.end(), p);
  }
  EXPECT_EQ(inside, solver.simplified_polygons());
  EXPECT_GT(pruned, 0u);  // textures were there to free

  SolveStats s2;
  auto simplified = Solve(scene, view, &s2);
  ASSERT_TRUE(simplified.ok());
  EXPECT_EQ(s2.simplified_clusters, solver.simplified_clusters());
  EXPECT_EQ(s2.simplified_polygons, solver.simplified_polygons());
  // (Not the texture nodes in all against s0's: the simplified clusters
  // shoot as one, so the walls' links, and their textures, differ. With
  // each polygon's own smallest element the walls' share moves by more than
  // the 2 far polygons' textures freed: 9,071 against 9,035. That the
  // simplified polygons lose theirs is asserted above, polygon by polygon.)
  std::vector<SimplifiedCluster> clusters;
  (*simplified)->ForEachSimplifiedCluster([&](const SimplifiedCluster& c) { clusters.push_back(c); });
  ASSERT_EQ(clusters.size(), boxes.size());
  // Every polygon of a simplified cluster shows that cluster's radiosity.
  const auto m2 = PolygonMeans(scene, **simplified);
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    if (polygon_cluster[p] == kNoChild) continue;
    EXPECT_EQ(glm::vec3(m2[p]), clusters[polygon_cluster[p]].radiosity) << "polygon " << p;
    EXPECT_EQ((*simplified)->RadiosityAt(p, 0.25f, 0.25f), clusters[polygon_cluster[p]].radiosity);
  }
  size_t patches = 0;
  (*simplified)->ForEachLeaf([&](const LeafPatch& patch) { patches += polygon_cluster[patch.polygon] != kNoChild; });
  EXPECT_EQ(patches, s2.simplified_polygons);  // one patch each
  // The room's light: the walls' power within 3% of the solve without
  // simplification, all polygons' together within 5%.
  double walls = 0.0, walls0 = 0.0, all = 0.0, all0 = 0.0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    const double a = PolygonArea(scene, p);
    if (p < 6) walls += a * m2[p].y, walls0 += a * m0[p].y;
    if (p != 6) all += a * m2[p].y, all0 += a * m0[p].y;
  }
  std::printf("simplification: %llu clusters, %llu of %zu polygons (%zu had textures), texture nodes %llu vs %llu, "
              "walls %.4f, all %.4f\n",
              static_cast<unsigned long long>(s2.simplified_clusters),
              static_cast<unsigned long long>(s2.simplified_polygons), scene.polygon_count(), pruned,
              static_cast<unsigned long long>(s2.texture_nodes), static_cast<unsigned long long>(s0.texture_nodes),
              walls / walls0, all / all0);
  EXPECT_NEAR(walls / walls0, 1.0, 0.03);
  EXPECT_NEAR(all / all0, 1.0, 0.05);
}

// A simplified cluster of polygons of different materials (the Cornell
// box's walls, seen from its camera at a pixel count that simplifies its
// large clusters): its polygons' irradiance is the cluster's own, its
// radiosity over its mean reflectance, not each material's view of it.
TEST(ShootingTest, SimplifiedClusterIrradianceIsTheClusters) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions o = Shoot();
  o.simplify_view = scene.cameras[0];
  o.simplify_pixels = 1e6;
  SolveStats s;
  auto solution = Solve(scene, o, &s);
  ASSERT_TRUE(solution.ok());
  ASSERT_GE(s.simplified_clusters, 1u);
  std::vector<SimplifiedCluster> clusters;
  (*solution)->ForEachSimplifiedCluster([&](const SimplifiedCluster& c) { clusters.push_back(c); });
  ASSERT_EQ(clusters.size(), s.simplified_clusters);
  std::vector<std::set<uint32_t>> materials(clusters.size());
  size_t inside = 0;
  (*solution)->ForEachLeaf([&](const LeafPatch& patch) {
    for (size_t i = 0; i < clusters.size(); ++i) {
      const SimplifiedCluster& k = clusters[i];
      if (patch.radiosity != k.radiosity) continue;
      materials[i].insert(scene.polygon_material[patch.polygon]);
      ++inside;
      for (int ch = 0; ch < 3; ++ch) EXPECT_FLOAT_EQ(patch.irradiance[ch] * k.reflectance[ch], k.radiosity[ch]);
      return;
    }
  });
  EXPECT_EQ(inside, s.simplified_polygons);
  size_t mixed = 0;  // clusters of more than one material: else each polygon's own would give the same answer
  for (const auto& m : materials) mixed += m.size() > 1 ? 1 : 0;
  EXPECT_GE(mixed, 1u);
}

}  // namespace
}  // namespace hrad
