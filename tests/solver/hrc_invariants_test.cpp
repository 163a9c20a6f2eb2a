// Structural checks of the standard solver's links and hierarchy.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <utility>

#include <gtest/gtest.h>

#include "hrad/solver.h"
#include "scene/procedural.h"
#include "solver/hrc_solver.h"

namespace hrad {
namespace {

// In a closed enclosure every point sees the rest of the scene through the
// links on its path to the root, so the area integral over each polygon of
// the form factors on the paths, sum over links of A_R F_RS, equals the
// polygon's area (to the quadrature's tolerance). A wrong coefficient, a link
// lost or duplicated in refinement, or a bad push would break it.
// The two solutions' leaves, in order, hold the same radiosity bit for bit.
void ExpectSameLeaves(const Solution& a, const Solution& b) {
  std::vector<glm::vec3> ra, rb;
  a.ForEachLeaf([&](const LeafPatch& l) { ra.push_back(l.radiosity); });
  b.ForEachLeaf([&](const LeafPatch& l) { rb.push_back(l.radiosity); });
  ASSERT_EQ(ra.size(), rb.size());
  for (size_t i = 0; i < ra.size(); ++i) ASSERT_EQ(ra[i], rb[i]) << "leaf " << i;
}

// The Cornell box solved with each of two option sets (null where a solve
// failed). Built in place: the solutions refer to the scene.
struct CornellTwice {
  CornellTwice(const SolverOptions& options_a, const SolverOptions& options_b) {
    EXPECT_TRUE(ValidateScene(scene, "cornell").ok());
    auto sa = Solve(scene, options_a, &stats_a);
    auto sb = Solve(scene, options_b, &stats_b);
    if (sa.ok()) a = std::move(*sa);
    if (sb.ok()) b = std::move(*sb);
  }
  CornellTwice(const CornellTwice&) = delete;
  CornellTwice& operator=(const CornellTwice&) = delete;
  Scene scene = MakeCornellBox();
  SolveStats stats_a, stats_b;
  std::unique_ptr<Solution> a, b;
};

// The coefficient integral over each polygon (see the next test), against
// its area: the largest difference.
double WorstIntegralError(const HrcSolver& solver, const Scene& scene, size_t* leaves) {
  const Hierarchy& h = solver.hierarchy();
  std::map<uint32_t, double> sum_at;  // element -> sum of the coefficients of the links arriving there
  for (const Link& l : solver.links()) {
    EXPECT_FALSE(l.a.is_cluster());  // 6 polygons: one leaf cluster, all links between elements
    EXPECT_FALSE(l.b.is_cluster());
    EXPECT_NE(h.element(l.a.index()).polygon, h.element(l.b.index()).polygon);
    const double k = static_cast<double>(l.unoccluded * l.visibility);
    sum_at[l.a.index()] += k;
    sum_at[l.b.index()] += k * static_cast<double>(h.Area(l.a.index()) / h.Area(l.b.index()));
  }
  double worst = 0.0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    double integral = 0.0;
    std::function<void(uint32_t, double)> walk = [&](uint32_t e, double above) {
      const double total = above + sum_at[e];
      if (h.IsLeaf(e)) {
        ++*leaves;
        integral += total * static_cast<double>(h.Area(e));
        return;
      }
      for (uint32_t k = 0; k < 4; ++k) walk(h.element(e).first_child + k, total);
    };
    walk(p, 0.0);
    worst = std::max(worst, std::abs(integral - static_cast<double>(h.Area(p))));
  }
  return worst;
}

// In a closed enclosure every point sees the rest of the scene through the
// links on its path to the root, so the area integral over each polygon of
// the form factors on the paths, sum over links of A_R F_RS, equals the
// polygon's area (to the quadrature's tolerance). A wrong coefficient, a link
// lost or duplicated in refinement, or a bad push would break it.
TEST(HrcInvariantsTest, LinksOfEachPolygonIntegrateToItsAreaInTheFurnace) {
  Scene scene = MakeFurnace(0.9f, 1.f);
  ASSERT_TRUE(ValidateScene(scene, "furnace").ok());
  auto vis = Visibility::Build(scene);
  ASSERT_TRUE(vis.ok());
  SolverOptions options;
  HrcSolver solver(scene, **vis, options);
  for (int it = 0; it < 3; ++it) {
    solver.Refine();
    solver.Gather();
    solver.PushPull();
  }
  size_t leaves = 0;
  EXPECT_LT(WorstIntegralError(solver, scene, &leaves), 2e-3);
  EXPECT_GT(leaves, 6u * 16u);  // refined well below the input polygons
}

// Refinement keeps the old links in place and either appends a few new ones
// or places them all by first node again (HrcSolver::Refine): through both,
// and until it settles, no link is lost or doubled.
TEST(HrcInvariantsTest, RefinementKeepsEveryLinkOnceUntilItSettles) {
  Scene scene = MakeFurnace(0.9f, 1.f);
  auto vis = Visibility::Build(scene);
  ASSERT_TRUE(vis.ok());
  SolverOptions options;
  options.epsilon = 2e-5;
  HrcSolver solver(scene, **vis, options);
  // The first refinement (from the root's self-link) places all its links;
  // a later one that appends leaves them out of first-node order.
  int appended = 0;
  for (int it = 0; it < 12; ++it) {
    const uint64_t refined = solver.Refine();
    solver.Gather();
    solver.PushPull();
    const std::vector<Link>& links = solver.links();
    // Every face sees every other, so the links between two faces' subtrees
    // cover the pairs of their points once: their share of the two
    // parameter domains, s^2 x s^2, sums to 1 exactly (dyadic), where one
    // lost or doubled link of any size moves it.
    const Hierarchy& h = solver.hierarchy();
    std::map<std::pair<uint32_t, uint32_t>, double> cover;
    for (const Link& l : links) {
      const ElementNode &a = h.element(l.a.index()), &b = h.element(l.b.index());
      const double sa = static_cast<double>(a.s), sb = static_cast<double>(b.s), share = sa * sa * sb * sb;
      cover[{std::min(a.polygon, b.polygon), std::max(a.polygon, b.polygon)}] += share;
    }
    ASSERT_EQ(cover.size(), 15u) << "iteration " << it;
    for (const auto& [faces, share] : cover) ASSERT_EQ(share, 1.0) << faces.first << "-" << faces.second << ", iteration " << it;
    size_t leaves = 0;
    EXPECT_LT(WorstIntegralError(solver, scene, &leaves), 2e-3) << "iteration " << it;
    const bool sorted = std::is_sorted(links.begin(), links.end(),
                                       [](const Link& x, const Link& y) { return x.a.raw() < y.a.raw(); });
    if (it == 0) {
      EXPECT_TRUE(sorted);
    }
    appended += sorted ? 0 : 1;
    if (refined == 0) break;
  }
  EXPECT_GT(appended, 0);
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// Refinement evaluates transfers in parallel: the answer must not depend on
// how many threads did it.
TEST(HrcInvariantsTest, SolutionDoesNotDependOnThreadCount) {
  SolverOptions one, three;
  one.threads = 1;
  three.threads = 3;
  const CornellTwice two(one, three);
  ASSERT_TRUE(two.a && two.b);
  EXPECT_EQ(two.stats_a.links, two.stats_b.links);
  EXPECT_EQ(two.stats_a.elements, two.stats_b.elements);
  EXPECT_EQ(two.stats_a.rays, two.stats_b.rays);
  ExpectSameLeaves(*two.a, *two.b);
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// The optional receiver-relative oracle refines beyond BFA, and only adds.
TEST(HrcInvariantsTest, VariationToleranceRefinesFurther) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions bfa, relative;
  relative.variation_tolerance = 0.02;
  SolveStats sb, sr;
  auto a = Solve(scene, bfa, &sb), b = Solve(scene, relative, &sr);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(sr.links, sb.links);
  EXPECT_GE(sr.elements, sb.elements);
  (*b)->ForEachLeaf([](const LeafPatch& l) {
    for (int c = 0; c < 3; ++c) ASSERT_TRUE(std::isfinite(l.radiosity[c]) && l.radiosity[c] >= 0.f);
  });
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// The links below a link whose shaft is proven empty take visibility 1
// without rays: what their rays would have found, so the solution is the
// same bit for bit, with fewer rays (transport/clear_shaft.h).
TEST(HrcInvariantsTest, ClearShaftsChangeTheRaysNotTheSolution) {
  SolverOptions proven, cast;
  proven.epsilon = cast.epsilon = 5e-5;
  cast.clear_shafts = false;
  const CornellTwice two(proven, cast);
  ASSERT_TRUE(two.a && two.b);
  EXPECT_EQ(two.stats_a.links, two.stats_b.links);
  EXPECT_EQ(two.stats_a.elements, two.stats_b.elements);
  EXPECT_LT(two.stats_a.rays, two.stats_b.rays * 3 / 4);
  ExpectSameLeaves(*two.a, *two.b);
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// Plain BFA (first) and partly blocked links weighted 8 (second), at `epsilon`.
std::pair<SolverOptions, SolverOptions> PlainAndWeighted(double epsilon) {
  std::pair<SolverOptions, SolverOptions> o;
  o.first.partial_visibility_weight = 1.0;
  o.second.partial_visibility_weight = 8.0;
  o.first.epsilon = o.second.epsilon = epsilon;
  return o;
}

// The leaves of polygon `p`.
size_t LeavesOf(const Solution& s, uint32_t p) {
  size_t n = 0;
  s.ForEachLeaf([&](const LeafPatch& l) { n += l.polygon == p ? 1 : 0; });
  return n;
}

// SolverOptions::partial_visibility_weight: a link split from one whose
// rays were partly blocked counts more in the power test, so the Cornell
// box's shadows are refined further than plain BFA refines them, on the
// floor (polygon 0 of MakeCornellBox's) where the boxes' shadows fall...
TEST(HrcInvariantsTest, PartlyBlockedLinksAreRefinedFurther) {
  const auto [plain, weighted] = PlainAndWeighted(SolverOptions{}.epsilon);
  const CornellTwice two(plain, weighted);
  ASSERT_TRUE(two.a && two.b);
  EXPECT_GT(two.stats_b.links, two.stats_a.links);
  EXPECT_GT(LeavesOf(*two.b, 0), LeavesOf(*two.a, 0));
}

// ... and a link that nothing blocks is decided as before: in a closed
// empty box (every link's rays unblocked) the weight changes nothing.
TEST(HrcInvariantsTest, PartialVisibilityWeightLeavesUnblockedLinksAlone) {
  Scene scene = MakeFurnace(0.5f, 1.f, 2);
  ASSERT_TRUE(ValidateScene(scene, "furnace").ok());
  const auto [plain, weighted] = PlainAndWeighted(5e-5);
  SolveStats sa, sb;
  auto a = Solve(scene, plain, &sa), b = Solve(scene, weighted, &sb);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(sa.links, sb.links);
  ExpectSameLeaves(**a, **b);
}

// A weight below 1 would refine partly blocked links less than BFA: refused.
TEST(HrcInvariantsTest, PartialVisibilityWeightBelowOneIsRefused) {
  const Scene scene = MakeCornellBox();
  SolverOptions options;
  options.partial_visibility_weight = 0.5;
  auto s = Solve(scene, options, nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("partial visibility"), std::string::npos);
}

}  // namespace
}  // namespace hrad
