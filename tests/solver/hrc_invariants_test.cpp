// Structural checks of the standard solver's links and hierarchy.
#include <cmath>
#include <functional>
#include <map>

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
  const Hierarchy& h = solver.hierarchy();
  std::map<uint32_t, double> sum_at;  // element -> sum of the coefficients of the links arriving there
  for (const Link& l : solver.links()) {
    ASSERT_FALSE(l.a.is_cluster());  // 6 polygons: one leaf cluster, all links between elements
    ASSERT_FALSE(l.b.is_cluster());
    ASSERT_NE(h.element(l.a.index()).polygon, h.element(l.b.index()).polygon);
    const double k = static_cast<double>(l.unoccluded * l.visibility);
    sum_at[l.a.index()] += k;
    sum_at[l.b.index()] += k * static_cast<double>(h.Area(l.a.index()) / h.Area(l.b.index()));
  }
  size_t leaves = 0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    double integral = 0.0;
    std::function<void(uint32_t, double)> walk = [&](uint32_t e, double above) {
      const double total = above + sum_at[e];
      if (h.IsLeaf(e)) {
        ++leaves;
        integral += total * static_cast<double>(h.Area(e));
        return;
      }
      for (uint32_t k = 0; k < 4; ++k) walk(h.element(e).first_child + k, total);
    };
    walk(p, 0.0);
    EXPECT_NEAR(integral, static_cast<double>(h.Area(p)), 2e-3) << "polygon " << p;
  }
  EXPECT_GT(leaves, 6u * 16u);  // refined well below the input polygons
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// Refinement evaluates transfers in parallel: the answer must not depend on
// how many threads did it.
TEST(HrcInvariantsTest, SolutionDoesNotDependOnThreadCount) {
  Scene scene = MakeCornellBox();
  ASSERT_TRUE(ValidateScene(scene, "cornell").ok());
  SolverOptions one, three;
  one.threads = 1;
  three.threads = 3;
  SolveStats s1, s3;
  auto a = Solve(scene, one, &s1), b = Solve(scene, three, &s3);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(s1.links, s3.links);
  EXPECT_EQ(s1.elements, s3.elements);
  EXPECT_EQ(s1.rays, s3.rays);
  std::vector<glm::vec3> ra, rb;
  (*a)->ForEachLeaf([&](const LeafPatch& l) { ra.push_back(l.radiosity); });
  (*b)->ForEachLeaf([&](const LeafPatch& l) { rb.push_back(l.radiosity); });
  ASSERT_EQ(ra.size(), rb.size());
  for (size_t i = 0; i < ra.size(); ++i) ASSERT_EQ(ra[i], rb[i]) << "leaf " << i;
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
