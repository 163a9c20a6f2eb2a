// Transfer coefficients with a cluster at one end: finite in every
// configuration (a NaN here spreads to every passive link above it).
#include <cmath>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "transport/transfer.h"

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

}  // namespace
}  // namespace hrad
