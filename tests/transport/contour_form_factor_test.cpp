// The double contour integral against Howell's closed forms, reciprocity, and
// the adaptive quadrature on skew pairs that touch (where its graded 1D rule
// does the work), and through FormFactor() as the near field by default.
#include "transport/contour_form_factor.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "transport/form_factor.h"
#include "howell_closed_forms.h"
#include "util/random.h"

namespace hrad::transport {
namespace {

using Quad = std::array<glm::vec3, 4>;
using Tri = std::array<glm::vec3, 3>;

// Parallelogram o, o + e1, o + e1 + e2, o + e2: front normal along e1 x e2.
Quad Rect(glm::vec3 o, glm::vec3 e1, glm::vec3 e2) { return {o, o + e1, o + e1 + e2, o + e2}; }

double RelErr(double value, double ref) { return std::abs(value - ref) / std::abs(ref); }

// The adaptive quadrature, far tighter than any default, over the smaller
// polygon of the two and carried to F_{R->E} by reciprocity (over a large
// floor it steps over the thin layer along a face standing on it).
double Reference(std::span<const glm::vec3> r, std::span<const glm::vec3> e) {
  FormFactorOptions tight;
  tight.rel_tol = 1e-9;
  tight.abs_tol = 1e-15;
  tight.max_depth = 20;
  tight.max_evaluations = 20000000;
  const double ar = geometry::Area(r), ae = geometry::Area(e);
  return ar <= ae ? PolygonToPolygonFormFactor(r, e, tight).value
                  : PolygonToPolygonFormFactor(e, r, tight).value * ae / ar;
}

TEST(ContourFormFactorTest, MatchesHowellForOpposedAndPerpendicularRectangles) {
  for (auto [a, b, c] : std::vector<std::array<float, 3>>{{1, 1, 1}, {1, 2, 1}, {2, 1, 0.5f}, {1, 1, 0.1f}}) {
    const Quad r = Rect({0, 0, 0}, {a, 0, 0}, {0, b, 0});
    const Quad e = Rect({0, 0, c}, {0, b, 0}, {a, 0, 0});
    EXPECT_LT(RelErr(ContourFormFactor(r, e).value, HowellParallel(static_cast<double>(a), static_cast<double>(b), static_cast<double>(c))), 1e-9) << a << " " << b << " " << c;
  }
  // Sharing an edge of length l along x: r in the floor (width w along y),
  // e standing on it (height h along z), facing each other.
  for (auto [l, w, h] : std::vector<std::array<float, 3>>{{1, 1, 1}, {1, 0.3f, 2.5f}, {2, 0.05f, 1}, {0.01f, 3, 3}}) {
    const Quad r = Rect({0, 0, 0}, {l, 0, 0}, {0, w, 0});
    const Quad e = Rect({0, 0, 0}, {0, 0, h}, {l, 0, 0});
    EXPECT_LT(RelErr(ContourFormFactor(r, e).value, HowellPerpendicular(static_cast<double>(l), static_cast<double>(w), static_cast<double>(h))), 1e-9) << l << " " << w << " " << h;
  }
}

// Pairs with no two edges parallel, touching at a corner or along a line
// that no edge of the other lies on: the graded rule's cases.
struct SkewPair {
  std::vector<glm::vec3> r, e;
};

std::vector<SkewPair> SkewPairs() {
  std::vector<SkewPair> pairs;
  Rng rng(7);
  const std::vector<glm::vec3> floor = {{-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1}};  // faces +y
  for (int i = 0; i < 6; ++i) {
    // A triangle standing on a corner inside the floor, its plane turned at random.
    const glm::vec3 spot(0.8f * (rng.Uniform() - 0.5f), 0.f, 0.8f * (rng.Uniform() - 0.5f));
    const glm::vec3 a = glm::normalize(glm::vec3(rng.Uniform() - 0.5f, 0.3f + rng.Uniform(), rng.Uniform() - 0.5f));
    const glm::vec3 b = glm::normalize(glm::vec3(rng.Uniform() - 0.5f, 0.3f + rng.Uniform(), rng.Uniform() - 0.5f));
    std::vector<glm::vec3> tri = {spot, spot + (0.05f + 0.4f * rng.Uniform()) * a, spot + (0.05f + 0.4f * rng.Uniform()) * b};
    if (glm::dot(geometry::Normal(tri), glm::vec3(0, 1, 0)) > 0.f) std::swap(tri[1], tri[2]);  // face the floor
    pairs.push_back({floor, tri});
  }
  // Two triangles of a fold that share one corner only, at a skew.
  pairs.push_back({{{0, 0, 0}, {0.2f, 0, 1}, {1, 0, 0.3f}}, {{0, 0, 0}, {0.9f, 0.7f, 0.1f}, {0.1f, 0.9f, 0.8f}}});
  return pairs;
}

TEST(ContourFormFactorTest, SkewPairsThatTouchMatchTheQuadratureAndAreReciprocal) {
  for (const SkewPair& p : SkewPairs()) {
    // FormFactor clips each to the other's front; the contour needs that.
    FormFactorOptions contour;
    contour.contour_near_field = true;
    const double rf = FormFactor(p.r, p.e, contour).value, er = FormFactor(p.e, p.r, contour).value;
    const double ref = Reference(p.r, p.e);
    std::printf("contour %.9g, reference %.9g\n", rf, ref);
    ASSERT_GT(ref, 1e-5);
    EXPECT_LT(RelErr(rf, ref), 2e-5) << rf << " against " << ref;
    const double ar = geometry::Area(p.r), ae = geometry::Area(p.e);
    // To the graded rule's accuracy: each direction works in its own frame
    // (measured 2.7e-9 apart at most).
    EXPECT_LT(RelErr(er * ae, rf * ar), 1e-7);
  }
}

TEST(ContourFormFactorTest, IsTheNearFieldByDefaultAtAFractionOfTheQuadraturesCost) {
  // A box's 10 cm side standing on a 2 m floor, turned off its axes, as
  // FormFactor() sees it: the floor clipped to the side's front.
  const Quad floor = Rect({-1, 0, 1}, {2, 0, 0}, {0, 0, -2});
  const glm::vec3 t = glm::normalize(glm::vec3(1, 0, 0.4f));
  const Quad side = Rect({0.1f, 0, 0.2f}, {0, 0.1f, 0}, 0.1f * t);
  for (bool from_floor : {true, false}) {
    const std::span<const glm::vec3> r = from_floor ? std::span<const glm::vec3>(floor) : side;
    const std::span<const glm::vec3> e = from_floor ? std::span<const glm::vec3>(side) : floor;
    const FormFactorResult by_default = FormFactor(r, e);
    FormFactorOptions quadrature;
    quadrature.contour_near_field = false;
    const FormFactorResult adaptive = FormFactor(r, e, quadrature);
    const double ref = Reference(r, e);
    std::printf("%s: contour %.9g (%d), quadrature %.9g (%d), reference %.9g\n", from_floor ? "floor" : "side",
                by_default.value, by_default.evaluations, adaptive.value, adaptive.evaluations, ref);
    EXPECT_LT(RelErr(by_default.value, ref), 1e-6);
    EXPECT_LT(RelErr(adaptive.value, ref), 1e-2);
    // Closed forms a quarter each (11 measured: the turned side's edges are
    // skew to the floor's, and take the graded rule).
    EXPECT_LT(by_default.evaluations, 20);
    // The quadrature over the floor needs its point kernels along the side's
    // foot (over the side, a few cells do).
    if (from_floor) {
      EXPECT_GT(adaptive.evaluations, 500);
      EXPECT_LT(20 * by_default.evaluations, adaptive.evaluations);
    }
  }
}

TEST(ContourFormFactorTest, DegenerateInputsGiveZeroNotNaN) {
  const Quad floor = Rect({0, 0, 0}, {1, 0, 0}, {0, 0, -1});
  const Tri flat = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(2, 0, 0)};  // no area
  EXPECT_EQ(ContourFormFactor(flat, floor).value, 0.0);
  EXPECT_EQ(ContourFormFactor(std::span<const glm::vec3>(flat.data(), 2), floor).value, 0.0);
  // A corner repeated (a triangle stored as a quad) changes nothing.
  const Quad wall = Rect({0, 0, 0}, {0, 1, 0}, {1, 0, 0});
  const Quad tri_as_quad = {glm::vec3(0, 0, 0), glm::vec3(0, 1, 0), glm::vec3(1, 0, 0), glm::vec3(1, 0, 0)};
  const Tri tri = {glm::vec3(0, 0, 0), glm::vec3(0, 1, 0), glm::vec3(1, 0, 0)};
  EXPECT_DOUBLE_EQ(ContourFormFactor(floor, tri_as_quad).value, ContourFormFactor(floor, tri).value);
  EXPECT_GT(ContourFormFactor(floor, wall).value, ContourFormFactor(floor, tri).value);
}

}  // namespace
}  // namespace hrad::transport
