// Refinement at any scale (SolverOptions::local_epsilon): a room is refined
// as it would be alone, however many rooms lie around it. Four Cornell
// boxes side by side, their openings in one plane, exchange no light. With
// only the first one lit it is refined as a lone box (the others are dark
// and cost nothing); with all four lit it must get the same links and
// radiosity. (The boxes stay in both scenes so that the scene's bounding
// box, which sets the visibility offset, is the same: with a lone box's
// smaller offset the four lit boxes were 1% brighter than it.) With one threshold for the whole scene (the paper's BFA,
// local_epsilon off) each box of four lit ones is refined as a lone box
// would be at four times epsilon.
#include <cmath>

#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "scene/procedural.h"
#include "transport/transfer.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

// Four copies of the Cornell box, 20 m apart along x (their openings all
// face one way from one plane, so that none sees into another); the first
// `lit` of them have their light on.
Scene Boxes(int lit) {
  const Scene box = MakeCornellBox();
  Scene s;
  s.materials = box.materials;
  // The same materials, every light off: for the dark boxes.
  const uint32_t dark = static_cast<uint32_t>(s.materials.size());
  for (Material m : box.materials) {
    m.emission = glm::vec3(0.f);
    s.materials.push_back(m);
  }
  for (int k = 0; k < 4; ++k) {
    const uint32_t base = static_cast<uint32_t>(s.positions.size());
    for (glm::vec3 p : box.positions) s.positions.push_back(p + glm::vec3(20.f * static_cast<float>(k), 0.f, 0.f));
    for (size_t p = 0; p < box.polygon_count(); ++p) {
      PolygonIndices i = box.polygons[p];
      for (uint32_t& v : i) v += base;
      s.polygons.push_back(i);
      s.polygon_material.push_back(box.polygon_material[p] + (k < lit ? 0 : dark));
    }
  }
  return s;
}

struct BoxSolve {
  uint64_t links = 0;
  std::vector<double> mean;    // area-weighted mean radiosity (largest channel) of each box
  std::vector<size_t> leaves;  // leaf elements of each box
};

// `boxes` is 1 (a lone box, its own scene) or 4 (Boxes(lit)).
BoxSolve SolveBoxes(int lit, Algorithm algorithm, bool local, int boxes = 4,
                    const SolverOptions& base = SolverOptions{}) {
  const Scene scene = boxes == 1 ? MakeCornellBox() : Boxes(lit);
  SolverOptions options = base;
  options.algorithm = algorithm;
  options.local_epsilon = local;
  SolveStats stats;
  auto solution = Solve(scene, options, &stats);
  EXPECT_TRUE(solution.ok()) << solution.status().message();
  BoxSolve r;
  if (!solution.ok()) return r;
  r.links = stats.links;
  const size_t per_box = scene.polygon_count() / static_cast<size_t>(boxes);
  std::vector<double> power(4), area(4);
  r.leaves.assign(4, 0);
  (*solution)->ForEachLeaf([&](const LeafPatch& p) {
    const size_t k = p.polygon / per_box;
    power[k] += static_cast<double>(std::max({p.radiosity.x, p.radiosity.y, p.radiosity.z}) * p.area);
    area[k] += static_cast<double>(p.area);
    ++r.leaves[k];
  });
  for (int k = 0; k < boxes; ++k) r.mean.push_back(power[static_cast<size_t>(k)] / area[static_cast<size_t>(k)]);
  return r;
}

class ScaleTest : public ::testing::TestWithParam<Algorithm> {};

TEST_P(ScaleTest, ABoxAmongFourIsSolvedAsALoneBox) {
  const BoxSolve one = SolveBoxes(1, GetParam(), true), four = SolveBoxes(4, GetParam(), true);
  ASSERT_EQ(four.mean.size(), 4u);
  // The first box: the same thresholds, hence the same links, rays and
  // radiosity, to rounding.
  EXPECT_NEAR(four.mean[0] / one.mean[0], 1.0, 1e-3);
  // The others: the same box with other cluster samples and rays.
  for (int k = 1; k < 4; ++k) EXPECT_NEAR(four.mean[static_cast<size_t>(k)] / one.mean[0], 1.0, 0.015) << k;
  // Every lit box has the links of a lone one (the dark ones need few).
  EXPECT_GT(static_cast<double>(four.links), 3.5 * static_cast<double>(one.links));

  // One threshold for the scene: each of four lit boxes refined as a lone
  // box at 4 x epsilon, about as many links for the four as for one.
  const BoxSolve one_global = SolveBoxes(1, GetParam(), false), four_global = SolveBoxes(4, GetParam(), false);
  EXPECT_LT(static_cast<double>(four_global.links), 2.0 * static_cast<double>(one_global.links));
}

// The smallest element follows each polygon, not the scene's bounds: a box
// among four, 60 m across, is subdivided as the lone box (its own scene,
// 0.96 m across). The bounding box set it before (1e-4 x diagonal^2: 0.36
// m^2 for the four, above any of the box's walls, which stayed whole).
TEST_P(ScaleTest, ABoxAmongFourIsSubdividedAsALoneBox) {
  SolverOptions fine;
  fine.epsilon = 2e-5;  // finer than the default, where the smallest element matters more
  const BoxSolve lone = SolveBoxes(1, GetParam(), true, 1, fine), four = SolveBoxes(4, GetParam(), true, 4, fine);
  ASSERT_EQ(four.leaves.size(), 4u);
  EXPECT_GT(lone.leaves[0], 200u);  // subdivided at all
  // Not to the element: the visibility offset (1e-5 x the diagonal) and the
  // cluster samples differ between the two scenes.
  EXPECT_NEAR(static_cast<double>(four.leaves[0]) / static_cast<double>(lone.leaves[0]), 1.0, 0.05)
      << four.leaves[0] << " leaves among four, " << lone.leaves[0] << " alone";
  EXPECT_NEAR(four.mean[0] / lone.mean[0], 1.0, 0.01);
}

// In a lone box the floor is what it always was: the box's links meet at
// the root (its clusters span the box), so the neighbourhood floor is 1e-4
// x the bounding diagonal squared, the old rule, which kept the elements
// beside the box's shared edges from gaining light (doc/solver.md, "The
// smallest element").
TEST_P(ScaleTest, ALoneBoxKeepsTheFloorOfItsBounds) {
  SolverOptions fine;
  fine.epsilon = 2e-5;
  SolverOptions old = fine;
  old.min_element_area = 1e-4 * (0.556 * 0.556 + 0.5488 * 0.5488 + 0.5592 * 0.5592);
  old.max_subdivision_depth = 0;
  const BoxSolve now = SolveBoxes(1, GetParam(), true, 1, fine), before = SolveBoxes(1, GetParam(), true, 1, old);
  EXPECT_NEAR(static_cast<double>(now.leaves[0]) / static_cast<double>(before.leaves[0]), 1.0, 0.01)
      << now.leaves[0] << " leaves, " << before.leaves[0] << " on the old rule";
  EXPECT_NEAR(now.mean[0] / before.mean[0], 1.0, 1e-3);
}

// The boxes exchange no light, at any level: no transfer between a node of
// one box and a node of another (clusters of each box, and its polygons)
// passes any light. Segments between points of one plane (two boxes'
// ceilings or back walls) ran in that plane past the side walls' edges
// before each end was lifted off its surface: 67 of these pairs saw each
// other, at visibility 0.25 to 0.75, and a solve lit the dark boxes.
TEST(ScaleTest, BoxesSideBySideSeeNoneOfEachOther) {
  const Scene scene = Boxes(1);
  const Hierarchy h(scene);
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  const TransferEvaluator transfer(h, visibility->get(), TransferOptions{});
  // The box a node lies in (boxes 20 m apart, each under 1 m), -1: several.
  auto box_of = [&](NodeId n) {
    if (h.Radius(n) > 2.f) return -1;
    return static_cast<int>(std::floor((h.Center(n).x + 5.f) / 20.f));
  };
  std::vector<NodeId> nodes;
  for (uint32_t c = 0; c < h.cluster_count(); ++c) nodes.push_back(NodeId::Cluster(c));
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) nodes.push_back(NodeId::Element(p));
  size_t pairs = 0, cluster_pairs = 0;
  for (NodeId a : nodes)
    for (NodeId b : nodes) {
      const int box_a = box_of(a), box_b = box_of(b);
      if (box_a < 0 || box_b < 0 || box_a == box_b) continue;
      const Transfer t = transfer.Evaluate(a, b);
      ++pairs;
      if (a.is_cluster() && b.is_cluster() && t.unoccluded > 0.f) ++cluster_pairs;
      EXPECT_EQ(t.coefficient, 0.f) << (a.is_cluster() ? "cluster " : "polygon ") << a.index() << " <- "
                                    << (b.is_cluster() ? "cluster " : "polygon ") << b.index() << ": visibility "
                                    << t.visibility;
    }
  EXPECT_GT(pairs, 3000u);
  EXPECT_GT(cluster_pairs, 100u);  // pairs the isotropic kernel couples, so that visibility alone must stop them
  // And a solve leaves the dark boxes dark.
  const BoxSolve one = SolveBoxes(1, Algorithm::kHrc, true);
  for (size_t k = 1; k < 4; ++k) EXPECT_EQ(one.mean[k], 0.0) << k;
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, ScaleTest, ::testing::Values(Algorithm::kHrc, Algorithm::kShoot),
                         [](const auto& p) { return p.param == Algorithm::kHrc ? "Hrc" : "Shoot"; });

}  // namespace
}  // namespace hrad
