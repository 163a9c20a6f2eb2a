// Transfer coefficients with a cluster at one end: finite in every
// configuration (a NaN here spreads to every passive link above it).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hierarchy/hierarchy.h"
#include "transport/form_factor.h"
#include "transport/transfer.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

// Two unit quads crossing at the origin: a floor (normal +y) and a wall
// (normal +x). Their cluster's bounding-box centre is the wall's centroid,
// and the wall is seen edge-on along the fall-back direction (+z) used
// when the centres coincide.
Scene MakeCross() {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    s.AddQuad(s.AddVertex(a), s.AddVertex(b), s.AddVertex(c), s.AddVertex(d), m);
  };
  quad({-0.5f, 0.f, -0.5f}, {-0.5f, 0.f, 0.5f}, {0.5f, 0.f, 0.5f}, {0.5f, 0.f, -0.5f});  // floor, +y
  quad({0.f, -0.5f, -0.5f}, {0.f, 0.5f, -0.5f}, {0.f, 0.5f, 0.5f}, {0.f, -0.5f, 0.5f});  // wall, +x
  return s;
}

TEST(TransferTest, ClusterKernelIsFiniteWhenCentresCoincide) {
  Scene scene = MakeCross();
  Hierarchy h(scene);
  ASSERT_NEAR(glm::length(h.Center(h.root()) - h.Center(NodeId::Element(1))), 0.f, 1e-6f);
  TransferEvaluator evaluator(h, nullptr, TransferOptions{});
  const Transfer t = evaluator.Evaluate(h.root(), NodeId::Element(1));
  EXPECT_TRUE(std::isfinite(t.unoccluded)) << t.unoccluded;
  EXPECT_TRUE(std::isfinite(t.coefficient)) << t.coefficient;
  EXPECT_TRUE(t.must_refine);  // the point model does not hold there
  EXPECT_TRUE(std::isfinite(evaluator.Unoccluded(h.root(), NodeId::Element(1))));
}

// The elements a refinement skips unevaluated (TransferEvaluator::
// FacesAway): those of one polygon, and those behind the other end's plane,
// which Evaluate() gives exactly 0 at no cost; the ones in front exchange light.
TEST(TransferTest, ElementsFacingAwayAreThoseEvaluatedToNothing) {
  Scene scene = MakeCross();
  Hierarchy h(scene);
  TransferEvaluator evaluator(h, nullptr, TransferOptions{});
  const uint32_t first = h.Subdivide(0);  // the floor's quarters
  int behind = 0, in_front = 0;
  for (uint32_t k = 0; k < 4; ++k) {
    const uint32_t quarter = first + k;
    for (uint32_t other = 0; other < 4; ++other) {
      if (other != k) {
        EXPECT_TRUE(evaluator.FacesAway(quarter, first + other));
      }
    }
    EXPECT_TRUE(evaluator.FacesAway(quarter, 0));  // its own polygon
    // The wall faces +x: the quarters at x < 0 lie behind it.
    const bool back = h.Center(NodeId::Element(quarter)).x < 0.f;
    EXPECT_EQ(evaluator.FacesAway(quarter, 1), back);
    EXPECT_EQ(evaluator.FacesAway(1, quarter), back);
    const Transfer t = evaluator.Evaluate(NodeId::Element(quarter), NodeId::Element(1));
    if (back) {
      ++behind;
      EXPECT_EQ(t.unoccluded, 0.f);
      EXPECT_EQ(t.kernel_evaluations, 0u);
    } else {
      ++in_front;
      EXPECT_GT(t.unoccluded, 0.f);
    }
  }
  EXPECT_EQ(behind, 2);
  EXPECT_EQ(in_front, 2);
}

// A link's near field on surfaces that touch or nearly touch, both
// directions, against the adaptive quadrature alone run tight over the
// smaller surface (over a floor it steps over the layer along a face
// standing on it) and carried over by reciprocity. By default it is the
// contour integral: each within 1e-5, for under a tenth of the evaluations
// of the quadrature. Where the quadrature is used (contour_near_field off;
// FormFactor's fall-back for polygons of many corners) its link tolerance
// (LinkFormFactorOptions: rel_tol 3e-3): each within 2%, all together within
// 0.5% of the power, for at most 0.85x the evaluations of FormFactor's own
// rel_tol (0.79 measured; bench/quadrature_accuracy measures both on
// thousands of such pairs).
TEST(TransferTest, ALinksNearFieldQuadratureIsCloseForLessWork) {
  using Quad = std::array<glm::vec3, 4>;
  const Quad floor = {glm::vec3(-1, 0, 1), glm::vec3(1, 0, 1), glm::vec3(1, 0, -1), glm::vec3(-1, 0, -1)};  // +y
  const std::array<Quad, 4> near = {{
      // a 0.1 m face standing on the floor, facing +x
      {glm::vec3(0.2f, 0, 0.05f), glm::vec3(0.2f, 0, -0.05f), glm::vec3(0.2f, 0.1f, -0.05f),
       glm::vec3(0.2f, 0.1f, 0.05f)},
      // a wall along the floor's edge, 1 mm above it, facing -x
      {glm::vec3(1, 0.001f, 1), glm::vec3(1, 2, 1), glm::vec3(1, 2, -1), glm::vec3(1, 0.001f, -1)},
      // a wall meeting the floor's edge, facing +z
      {glm::vec3(-1, 0, -1), glm::vec3(1, 0, -1), glm::vec3(1, 1.5f, -1), glm::vec3(-1, 1.5f, -1)},
      // a 0.3 m face 1 cm above the floor, facing down
      {glm::vec3(0.0f, 0.01f, 0.3f), glm::vec3(0.0f, 0.01f, 0.0f), glm::vec3(0.3f, 0.01f, 0.0f),
       glm::vec3(0.3f, 0.01f, 0.3f)},
  }};
  transport::FormFactorOptions tight;
  tight.rel_tol = 1e-8;
  tight.abs_tol = 1e-14;
  tight.max_evaluations = 20000000;
  tight.graded_rules = false;  // the adaptive quadrature alone, over the whole receiver
  const transport::FormFactorOptions contour = TransferOptions{}.form_factor;
  EXPECT_TRUE(contour.contour_near_field);
  transport::FormFactorOptions link = contour, plain;
  link.contour_near_field = plain.contour_near_field = false;
  EXPECT_EQ(link.rel_tol, LinkFormFactorOptions().rel_tol);
  double link_evaluations = 0.0, default_evaluations = 0.0, contour_evaluations = 0.0, power = 0.0, power_error = 0.0;
  for (size_t k = 0; k < near.size(); ++k) {
    const Quad& face = near[k];
    for (int dir = 0; dir < 2; ++dir) {
      SCOPED_TRACE("pair " + std::to_string(k) + (dir == 0 ? ", floor receiving" : ", floor emitting"));
      const Quad& r = dir == 0 ? floor : face;
      const Quad& e = dir == 0 ? face : floor;
      const double ar = geometry::Area(std::span<const glm::vec3>(r)), ae = geometry::Area(std::span<const glm::vec3>(e));
      const double exact = ar <= ae ? transport::FormFactor(r, e, tight).value
                                    : transport::FormFactor(e, r, tight).value * ae / ar;
      const transport::FormFactorResult by_contour = transport::FormFactor(r, e, contour);
      EXPECT_LT(std::abs(by_contour.value - exact), 1e-5 * exact) << by_contour.value << " against " << exact;
      contour_evaluations += by_contour.evaluations;
      const transport::FormFactorResult got = transport::FormFactor(r, e, link);
      ASSERT_GT(exact, 0.0);
      EXPECT_EQ(got.rule_order, 0) << "not the quadrature";
      EXPECT_LT(std::abs(got.value - exact), 0.02 * exact) << got.value << " against " << exact;
      link_evaluations += got.evaluations;
      default_evaluations += transport::FormFactor(r, e, plain).evaluations;
      power += exact * ar;
      power_error += std::abs(got.value - exact) * ar;
    }
  }
  std::printf("  link quadrature: %.3g of the default's evaluations, power error %.2e; contour: %.3g of them\n",
              link_evaluations / default_evaluations, power_error / power, contour_evaluations / link_evaluations);
  EXPECT_LT(contour_evaluations, 0.1 * link_evaluations);
  EXPECT_LT(link_evaluations, 0.85 * default_evaluations);
  EXPECT_LT(power_error, 0.005 * power);
}

// A floor and a wall meeting at an edge, and a low wall across the floor
// halfway out: the floor's far half sees none of the wall, its near half
// all of it. The link's visibility is the part of F A that the near half
// carries, most of it near the edge. Its four rays, the emitter's end drawn
// by solid angle, must find that on average over the pair's seeds; with
// both ends drawn by area they found the plain fraction of unblocked
// pairs instead (0.53 and 0.55 against 0.73: the floor and the wall darker for it).
TEST(TransferTest, ALinksVisibilityIsUnbiasedWhereTheKernelIsConcentrated) {
  using Quad = std::array<glm::vec3, 4>;
  const Quad floor = {glm::vec3(0, 0, 0), glm::vec3(0, 0, 1), glm::vec3(1, 0, 1), glm::vec3(1, 0, 0)};  // +y
  const Quad wall = {glm::vec3(0, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, 1, 1), glm::vec3(0, 0, 1)};   // +x
  const Quad low = {glm::vec3(0.5f, 0, -10), glm::vec3(0.5f, 0.5f, -10), glm::vec3(0.5f, 0.5f, 11),
                    glm::vec3(0.5f, 0, 11)};
  Scene scene;
  const uint32_t m = scene.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  for (const Quad& q : {floor, wall, low})
    scene.AddQuad(scene.AddVertex(q[0]), scene.AddVertex(q[1]), scene.AddVertex(q[2]), scene.AddVertex(q[3]), m);
  Hierarchy h(scene);
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  transport::FormFactorOptions tight;
  tight.rel_tol = 1e-7;
  tight.abs_tol = 1e-14;
  tight.max_evaluations = 20000000;
  const Quad near_half = {glm::vec3(0, 0, 0), glm::vec3(0, 0, 1), glm::vec3(0.5f, 0, 1), glm::vec3(0.5f, 0, 0)};
  const double expected =
      transport::FormFactor(near_half, wall, tight).value * 0.5 / transport::FormFactor(floor, wall, tight).value;
  ASSERT_GT(expected, 0.6);  // more than the near half's share of the area: the kernel is near the edge
  for (int dir = 0; dir < 2; ++dir) {
    const NodeId r = NodeId::Element(dir == 0 ? 0 : 1), e = NodeId::Element(dir == 0 ? 1 : 0);
    constexpr int kSeeds = 4000;
    double sum = 0.0;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      TransferOptions options;
      options.seed = static_cast<uint64_t>(seed);
      const Transfer t = TransferEvaluator(h, visibility->get(), options).Evaluate(r, e);
      ASSERT_GE(t.visibility, 0.f);
      ASSERT_LE(t.visibility, 1.f);
      sum += static_cast<double>(t.visibility);
    }
    std::printf("  %s: mean visibility %.4f, exact %.4f\n", dir == 0 ? "floor <- wall" : "wall <- floor", sum / kSeeds,
                expected);
    EXPECT_NEAR(sum / kSeeds, expected, 0.012) << (dir == 0 ? "floor receiving" : "wall receiving");
  }
}

// A cluster's samples that a link's unblocked rays saw (Transfer::
// emitter_seen): the parts of it that exchange the link's light. Two
// squares face a small receiver above them, one in the open, one under a
// roof; only samples on the open one may be marked, and some are.
TEST(TransferTest, TheSamplesALinkSeesAreTheClustersExposedParts) {
  Scene scene;
  const uint32_t m = scene.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    scene.AddQuad(scene.AddVertex(a), scene.AddVertex(b), scene.AddVertex(c), scene.AddVertex(d), m);
  };
  quad({-2, 0, -0.5f}, {-2, 0, 0.5f}, {-1, 0, 0.5f}, {-1, 0, -0.5f});          // 0: open, +y
  quad({1, 0, -0.5f}, {1, 0, 0.5f}, {2, 0, 0.5f}, {2, 0, -0.5f});              // 1: roofed, +y
  quad({0.9f, 0.1f, -0.6f}, {2.1f, 0.1f, -0.6f}, {2.1f, 0.1f, 0.6f}, {0.9f, 0.1f, 0.6f});  // 2: the roof, -y
  quad({-0.05f, 2, -0.05f}, {0.05f, 2, -0.05f}, {0.05f, 2, 0.05f}, {-0.05f, 2, 0.05f});    // 3: receiver, -y
  Hierarchy h(scene);
  auto visibility = Visibility::Build(scene);
  ASSERT_TRUE(visibility.ok());
  const uint32_t root = h.root().index();
  bool sampled_roofed = false;
  for (uint32_t k = 0; k < std::min(h.sample_count(root), 8u); ++k) sampled_roofed |= h.SamplePlaceOf(root, k).polygon == 1;
  ASSERT_TRUE(sampled_roofed);  // else the test shows nothing
  TransferOptions options;
  options.visibility_samples = 16;
  const Transfer t = TransferEvaluator(h, visibility->get(), options).Evaluate(NodeId::Element(3), h.root());
  ASSERT_GT(t.visibility, 0.f);
  EXPECT_NE(t.emitter_seen, 0);
  EXPECT_EQ(t.receiver_seen, 0);  // a surface end has no samples
  for (uint32_t k = 0; k < 8; ++k)
    if (t.emitter_seen >> k & 1u) {
      EXPECT_EQ(h.SamplePlaceOf(root, k).polygon, 0u) << "sample " << k;
    }
}

}  // namespace
}  // namespace hrad
