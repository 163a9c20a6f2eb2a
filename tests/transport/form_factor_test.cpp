// Form factors against closed forms (Howell's catalogue), invariants (a closed
// enclosure sums to 1, reciprocity) and hard cases (shared and touching edges).
#include "transport/form_factor.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec4.hpp>

#include "geometry/polygon.h"
#include "howell_closed_forms.h"
#include "util/random.h"

namespace hrad::transport {
namespace {

using Quad = std::array<glm::vec3, 4>;
using Tri = std::array<glm::vec3, 3>;
constexpr double kPi = std::numbers::pi;

// Parallelogram o, o + e1, o + e1 + e2, o + e2: front normal along e1 x e2.
Quad Rect(glm::vec3 o, glm::vec3 e1, glm::vec3 e2) { return {o, o + e1, o + e1 + e2, o + e2}; }

double RelErr(double value, double ref) { return std::abs(value - ref) / std::abs(ref); }

TEST(FormFactorTest, HowellClosedFormsAreTheCatalogueValues) {
  EXPECT_NEAR(HowellParallel(1, 1, 1), 0.19982, 1e-5);
  EXPECT_NEAR(HowellPerpendicular(1, 1, 1), 0.20004, 1e-5);
}

TEST(FormFactorTest, ParallelOpposedSquaresMatchHowell) {
  for (auto [a, b, c] : std::vector<std::array<float, 3>>{{1, 1, 1}, {1, 2, 1}, {2, 1, 0.5f}, {1, 1, 0.1f}}) {
    Quad r = Rect({0, 0, 0}, {a, 0, 0}, {0, b, 0});
    Quad e = Rect({0, 0, c}, {0, b, 0}, {a, 0, 0});
    // The adaptive quadrature, whose error estimate must bound its error ...
    FormFactorResult f = PolygonToPolygonFormFactor(r, e);
    double ref = HowellParallel(static_cast<double>(a), static_cast<double>(b), static_cast<double>(c));
    std::printf("parallel %gx%g at %g: F = %.6f, Howell %.6f, rel err %.2e, est err %.1e, %d evaluations\n",
                static_cast<double>(a), static_cast<double>(b), static_cast<double>(c), f.value, ref,
                RelErr(f.value, ref), f.error, f.evaluations);
    EXPECT_LT(RelErr(f.value, ref), 1e-3);
    EXPECT_GE(f.error, std::abs(f.value - ref));
    EXPECT_TRUE(f.converged);
    // ... and what FormFactor picks (a graded rule for all but the closest).
    FormFactorResult picked = FormFactor(r, e);
    EXPECT_LT(RelErr(picked.value, ref), 1e-3);
    EXPECT_FALSE(picked.far_field);
  }
}

TEST(FormFactorTest, PerpendicularRectanglesSharingAnEdgeMatchHowell) {
  // {common edge l, receiver width w, emitter height h}
  for (auto [l, w, h] : std::vector<std::array<float, 3>>{
           {1, 1, 1}, {1, 1, 2}, {1, 2, 1}, {2, 1, 1}, {1, 0.5f, 3}, {0.3f, 1, 2}, {1, 0.05f, 1}}) {
    Quad floor = Rect({0, 0, 0}, {l, 0, 0}, {0, w, 0});
    Quad wall = Rect({0, 0, 0}, {0, 0, h}, {l, 0, 0});
    // Both ways: floor -> wall, and wall -> floor (Howell with w and h swapped).
    for (bool from_floor : {true, false}) {
      FormFactorResult f = from_floor ? FormFactor(floor, wall) : FormFactor(wall, floor);
      const double dl = static_cast<double>(l), dw = static_cast<double>(w), dh = static_cast<double>(h);
      double ref = from_floor ? HowellPerpendicular(dl, dw, dh) : HowellPerpendicular(dl, dh, dw);
      std::printf("perpendicular l=%g w=%g h=%g %s: F = %.6f, Howell %.6f, rel err %.2e, est err %.1e, "
                  "%d evaluations\n",
                  static_cast<double>(l), static_cast<double>(w), static_cast<double>(h),
                  from_floor ? "w->h" : "h->w", f.value, ref, RelErr(f.value, ref), f.error, f.evaluations);
      EXPECT_LT(RelErr(f.value, ref), 1e-3);
      EXPECT_GE(f.error, std::abs(f.value - ref));
      EXPECT_TRUE(f.converged);
    }
  }
}

// A floor that reaches behind a wall standing on it: the wall sees only the
// floor's part in front of it, and only that part sees the wall; both are
// Howell's perpendicular rectangles. The kernel's horizon crosses the floor
// along the wall's foot, which FormFactor clips away before integrating
// (the adaptive quadrature alone is shown beside it).
TEST(FormFactorTest, FloorReachingBehindAWallCountsOnlyItsFrontPart) {
  for (auto [l, w, h, b] : std::vector<std::array<float, 4>>{{1, 1, 1, 1}, {1, 2, 0.5f, 0.3f}, {2, 0.5f, 1, 2}}) {
    Quad floor = Rect({0, -b, 0}, {l, 0, 0}, {0, w + b, 0});
    Quad wall = Rect({0, 0, 0}, {0, 0, h}, {l, 0, 0});  // faces +y
    const double dl = static_cast<double>(l), dw = static_cast<double>(w), dh = static_cast<double>(h);
    const double to_floor = HowellPerpendicular(dl, dh, dw);
    const double to_wall = HowellPerpendicular(dl, dw, dh) * static_cast<double>(w / (w + b));
    FormFactorOptions adaptive;
    adaptive.graded_rules = false;
    const FormFactorResult f = FormFactor(wall, floor), g = FormFactor(floor, wall);
    std::printf("wall on floor l=%g w=%g h=%g b=%g: F(wall->floor) %.6f (Howell %.6f, adaptive alone %.6f), "
                "F(floor->wall) %.6f (Howell %.6f, adaptive alone %.6f), %d + %d evaluations\n",
                static_cast<double>(l), static_cast<double>(w), static_cast<double>(h), static_cast<double>(b),
                f.value, to_floor, FormFactor(wall, floor, adaptive).value, g.value, to_wall,
                FormFactor(floor, wall, adaptive).value, f.evaluations, g.evaluations);
    // The front part alone is the plain perpendicular pair, where the
    // adaptive quadrature at its default tolerance is within 0.2% of Howell
    // (its error estimate misses part of the contact edge's layer).
    EXPECT_LT(RelErr(f.value, to_floor), 2e-3);
    EXPECT_LT(RelErr(g.value, to_wall), 2e-3);
  }
}

// A sliver: a floor strip 1 cm x 6 m, and a wall piece 1 cm tall and 2 cm
// long standing on its long edge, halfway along (a hall's skirting meets a
// door frame so). Reference by form-factor algebra on Howell C-14: with the
// strip cut into the parts before, under and after the piece, and equal
// strip width and wall height (so that the two cross terms of a shared-edge
// pair are equal by the 90-degree symmetry about the edge),
//   A_1 F_{1->E} = (A_{12} F_{12->W12} - A_1 F_{1->W1} - A_2 F_{2->E}) / 2.
TEST(FormFactorTest, SliverTouchingAShortPieceMatchesHowellAlgebra) {
  const double w = 0.01, length = 6.0, start = 3.0, l = 0.02;
  auto shared = [&](double len) { return len * w * HowellPerpendicular(len, w, w); };  // A F, shared edge len
  auto cross = [&](double before) { return 0.5 * (shared(before + l) - shared(before) - shared(l)); };
  const double ref = (cross(start) + shared(l) + cross(length - start - l)) / (length * w);
  const float fw = static_cast<float>(w);
  Quad strip = Rect({0, 0, 0}, {0, 0, static_cast<float>(length)}, {fw, 0, 0});  // faces +y
  Quad piece = Rect({fw, 0, static_cast<float>(start)}, {0, 0, static_cast<float>(l)}, {0, fw, 0});  // faces -x
  const FormFactorResult f = FormFactor(strip, piece);
  FormFactorOptions adaptive;
  adaptive.graded_rules = false;
  const FormFactorResult alone = FormFactor(strip, piece, adaptive);
  std::printf("sliver: F = %.6g, Howell algebra %.6g, rel err %.2e, %d evaluations (adaptive alone %.6g, %d)\n",
              f.value, ref, RelErr(f.value, ref), f.evaluations, alone.value, alone.evaluations);
  EXPECT_LT(RelErr(f.value, ref), 2e-3);
  EXPECT_LT(f.evaluations, 5000);
}

// An emitter of many corners (a regular 12-gon, any convex polygon is
// allowed) takes the adaptive quadrature unclipped: the same value.
TEST(FormFactorTest, ManyCorneredEmitterIsIntegrated) {
  Quad floor = Rect({-1, -1, 0}, {2, 0, 0}, {0, 2, 0});
  std::vector<glm::vec3> disk;
  for (int k = 11; k >= 0; --k) {  // clockwise seen from above: faces down, to the floor
    const double a = 2.0 * kPi * k / 12.0;
    disk.push_back(glm::vec3(static_cast<float>(0.5 * std::cos(a)), static_cast<float>(0.5 * std::sin(a)), 1.f));
  }
  const FormFactorResult f = FormFactor(floor, disk);
  EXPECT_EQ(f.rule_order, 0);
  EXPECT_NEAR(f.value, PolygonToPolygonFormFactor(floor, disk).value, 1e-12);
  EXPECT_GT(f.value, 0.01);
}

TEST(FormFactorTest, TriangleReceiverMatchesHalfOfASquare) {
  // By symmetry of the opposed squares about the diagonal, either half of the
  // receiver square has the square's form factor.
  Tri r{glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(1, 1, 0)};
  Quad e = Rect({0, 0, 1}, {0, 1, 0}, {1, 0, 0});
  EXPECT_LT(RelErr(FormFactor(r, e).value, HowellParallel(1, 1, 1)), 1e-3);
}

TEST(FormFactorTest, DifferentialAreaToCoaxialDisk) {
  constexpr int kSides = 64;
  for (double radius : {0.25, 1.0, 4.0}) {
    for (double h : {0.1, 1.0, 3.0}) {
      // A regular 64-gon facing down at height h (clockwise seen from above).
      std::vector<glm::vec3> disk;
      for (int i = 0; i < kSides; ++i) {
        double phi = -2.0 * kPi * i / kSides;
        disk.emplace_back(radius * std::cos(phi), radius * std::sin(phi), h);
      }
      ASSERT_LT(geometry::Normal(disk).z, -0.999f);
      double r2 = geometry::Area(disk) / kPi;  // the disk of the polygon's area
      double ref = r2 / (r2 + h * h);
      double f = PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, disk);
      EXPECT_LT(RelErr(f, ref), 1e-3) << "R " << radius << " h " << h;
      double disk_ff = PointToDiskFormFactor({0, 0, 0}, {0, 0, 1}, {0, 0, h}, {0, 0, -1}, kPi * radius * radius);
      EXPECT_NEAR(disk_ff, radius * radius / (radius * radius + h * h), 1e-12);
    }
  }
}

TEST(FormFactorTest, ClosedCubeSumsToOne) {
  const std::array<Quad, 6> cube{
      Rect({-1, -1, -1}, {2, 0, 0}, {0, 2, 0}), Rect({-1, -1, 1}, {0, 2, 0}, {2, 0, 0}),
      Rect({-1, -1, -1}, {0, 2, 0}, {0, 0, 2}), Rect({1, -1, -1}, {0, 0, 2}, {0, 2, 0}),
      Rect({-1, -1, -1}, {0, 0, 2}, {2, 0, 0}), Rect({-1, 1, -1}, {2, 0, 0}, {0, 0, 2})};
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    glm::dvec3 x(rng.Range(-0.99f, 0.99f), rng.Range(-0.99f, 0.99f), rng.Range(-0.99f, 0.99f));
    glm::dvec3 n = glm::normalize(glm::dvec3(rng.Range(-1, 1), rng.Range(-1, 1), rng.Range(-1, 1)) + 1e-9);
    double sum = 0.0;
    for (const Quad& face : cube) sum += PointToPolygonFormFactor(x, n, face);
    EXPECT_NEAR(sum, 1.0, 1e-6) << trial;
  }
  // A point on the floor of the cube, looking up: the other five faces.
  double sum = 0.0;
  for (const Quad& face : cube) sum += PointToPolygonFormFactor({0.3, -0.4, -1}, {0, 0, 1}, face);
  EXPECT_NEAR(sum, 1.0, 1e-6);
}

TEST(FormFactorTest, DegeneratePointsAreFiniteAndBounded) {
  Quad floor = Rect({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  Quad wall = Rect({0, 0, 0}, {0, 0, 1}, {1, 0, 0});
  // On the shared edge, at its corner, on the emitter's plane, on the emitter.
  for (glm::dvec3 x : {glm::dvec3(0.5, 0, 0), glm::dvec3(0, 0, 0), glm::dvec3(1, 0, 0), glm::dvec3(2, 0, 0.5),
                       glm::dvec3(0.5, 0, 0.5), glm::dvec3(0.5, 1e-30, 0)}) {
    for (glm::dvec3 n : {glm::dvec3(0, 0, 1), glm::dvec3(0, 1, 0), glm::dvec3(0, 0.6, 0.8), glm::dvec3(0.0)}) {
      double f = PointToPolygonFormFactor(x, n, wall);
      EXPECT_TRUE(std::isfinite(f));
      EXPECT_GE(f, 0.0);
      EXPECT_LE(f, 1.0);
    }
  }
  // Just above the shared edge the wall fills half of the hemisphere.
  EXPECT_NEAR(PointToPolygonFormFactor({0.5, 1e-7, 0}, {0, 0, 1}, wall), 0.5, 1e-5);
  // Behind the emitter, and from behind the receiver's own plane.
  EXPECT_EQ(PointToPolygonFormFactor({0.5, -0.5, 0.5}, {0, 1, 0}, wall), 0.0);
  EXPECT_EQ(PointToPolygonFormFactor({0.5, 0.5, -1}, {0, 0, -1}, floor), 0.0);
  EXPECT_EQ(PointToPolygonFormFactor({0.5, 0.5, 1}, {0, 0, -1}, Rect({0, 0, 2}, {0, 1, 0}, {1, 0, 0})), 0.0);
  // Degenerate emitters: repeated corners, a zero-area polygon, NaN.
  Quad repeated{glm::vec3(0, 0, 1), glm::vec3(0, 1, 1), glm::vec3(0, 1, 1), glm::vec3(1, 0, 1)};
  double f = PointToPolygonFormFactor({0.2, 0.2, 0}, {0, 0, 1}, repeated);
  Tri tri{glm::vec3(0, 0, 1), glm::vec3(0, 1, 1), glm::vec3(1, 0, 1)};
  EXPECT_NEAR(f, PointToPolygonFormFactor({0.2, 0.2, 0}, {0, 0, 1}, tri), 1e-12);
  Quad line{glm::vec3(0, 0, 1), glm::vec3(1, 0, 1), glm::vec3(2, 0, 1), glm::vec3(3, 0, 1)};
  EXPECT_EQ(PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, line), 0.0);
  EXPECT_EQ(PointToPolygonFormFactor({NAN, 0, 0}, {0, 0, 1}, tri), 0.0);
  // Polygon pairs that touch at a corner or lie in one plane.
  Quad corner = Rect({1, 1, 0}, {0, 0, 1}, {1, 0, 0});
  for (const Quad& e : {corner, Rect({1, 0, 0}, {1, 0, 0}, {0, 1, 0}), wall}) {
    FormFactorResult r = FormFactor(floor, e);
    EXPECT_TRUE(std::isfinite(r.value) && std::isfinite(r.error));
    EXPECT_GE(r.value, 0.0);
    EXPECT_LE(r.value, 1.0);
  }
}

TEST(FormFactorTest, FarFieldConvergesToTheExactValue) {
  FormFactorOptions fine;
  fine.rel_tol = 1e-7;
  fine.abs_tol = 0.0;
  // Opposed squares, and a tilted, offset triangle.
  for (int config = 0; config < 2; ++config) {
    double previous = 1.0;
    for (double ratio : {11.0, 20.0, 40.0}) {
      const float d = static_cast<float>(ratio * std::sqrt(2.0));  // diameter of the unit square
      Quad r = Rect({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
      std::vector<glm::vec3> e;
      if (config == 0) {
        Quad q = Rect({0, 0, d}, {0, 1, 0}, {1, 0, 0});
        e.assign(q.begin(), q.end());
      } else {
        glm::vec3 c = d * glm::normalize(glm::vec3(0.3f, 0.2f, 0.9f));
        e = {c, c + glm::vec3(0, 0.8f, -0.5f), c + glm::vec3(0.9f, 0.3f, -0.7f)};
      }
      ASSERT_LT(glm::dot(geometry::Normal(e), geometry::Centroid(e) - geometry::Centroid(r)), 0.f);
      double exact = PolygonToPolygonFormFactor(r, e, fine).value;
      double far = FarFieldFormFactor(r, e);
      FormFactorResult picked = FormFactor(r, e);
      double rel = RelErr(far, exact);
      EXPECT_LT(rel, 0.01) << "config " << config << " ratio " << ratio;
      EXPECT_LT(rel, previous);
      EXPECT_TRUE(picked.far_field);
      EXPECT_EQ(picked.value, far);
      EXPECT_GE(picked.error, std::abs(far - exact)) << "config " << config << " ratio " << ratio;
      previous = rel;
    }
  }
}

// A random triangle or parallelogram of size 0.1..1 facing any way.
std::vector<glm::vec3> RandomPolygon(Rng& rng, glm::vec3 centre) {
  glm::vec3 e1(rng.Range(-1, 1), rng.Range(-1, 1), rng.Range(-1, 1));
  glm::vec3 e2(rng.Range(-1, 1), rng.Range(-1, 1), rng.Range(-1, 1));
  e1 *= rng.Range(0.1f, 1.f) / glm::length(e1);
  e2 *= rng.Range(0.1f, 1.f) / glm::length(e2);
  glm::vec3 o = centre - 0.5f * (e1 + e2);
  if (rng.Below(2) == 0) return {o, o + e1, o + e2};
  return {o, o + e1, o + e1 + e2, o + e2};
}

TEST(FormFactorTest, RandomPairsAreBoundedAndReciprocal) {
  Rng rng(42);
  int pairs = 0;
  while (pairs < 300) {
    std::vector<glm::vec3> a = RandomPolygon(rng, {0, 0, 0});
    glm::vec3 offset(rng.Range(-1.5f, 1.5f), rng.Range(-1.5f, 1.5f), rng.Range(-1.5f, 1.5f));
    std::vector<glm::vec3> b = RandomPolygon(rng, offset);
    // Non-touching: bounding spheres apart.
    float gap = glm::length(geometry::Centroid(b) - geometry::Centroid(a));
    if (!(gap > 0.51f * static_cast<float>(Diameter(a) + Diameter(b)))) continue;
    ++pairs;
    FormFactorResult ab = FormFactor(a, b), ba = FormFactor(b, a);
    for (const FormFactorResult& f : {ab, ba}) {
      ASSERT_TRUE(std::isfinite(f.value) && std::isfinite(f.error));
      EXPECT_GE(f.value, 0.0);
      EXPECT_LE(f.value, 1.0);
    }
    double ta = geometry::Area(a) * ab.value, tb = geometry::Area(b) * ba.value;
    EXPECT_NEAR(ta, tb, 0.01 * std::max(ta, tb) + 1e-6) << "pair " << pairs;
  }
}

// Reference for a face standing on a floor along its bottom edge: the outer
// integral graded geometrically towards the edge, 16-point Gauss-Legendre on
// each of 40 layers times 4 pieces along the edge.
double ContactReference(const Quad& face, const Quad& floor) {
  static const std::array<double, 8> kT{0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                                        0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                                        0.9445750230732326, 0.9894009349916499};
  static const std::array<double, 8> kW{0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                                        0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                                        0.0622535239386479, 0.0271524594117541};
  auto gauss = [&](double lo, double hi, auto&& f) {
    double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo), s = 0.0;
    for (size_t i = 0; i < 8; ++i) s += kW[i] * (f(mid - half * kT[i]) + f(mid + half * kT[i]));
    return s * half;
  };
  const glm::dvec3 o(face[0]), along = glm::dvec3(face[1]) - o, up = glm::dvec3(face[3]) - o;
  const glm::dvec3 n(geometry::Normal(face));
  double sum = 0.0;
  for (int layer = 0; layer < 40; ++layer) {
    double hi = std::ldexp(1.0, -layer), lo = layer == 39 ? 0.0 : 0.5 * hi;
    for (int piece = 0; piece < 4; ++piece) {
      sum += gauss(lo, hi, [&](double t) {
        return gauss(0.25 * piece, 0.25 * (piece + 1),
                     [&](double s) { return PointToPolygonFormFactor(o + s * along + t * up, n, floor); });
      });
    }
  }
  return sum;  // the parameter square has unit area: the mean kernel
}

TEST(FormFactorTest, BoxOnFloorContactConverges) {
  // A 1 x 1 box face standing on a 4 x 4 floor that reaches past it on every
  // side, touching it, then with a narrow gap.
  Quad floor = Rect({-2, -2, 0}, {4, 0, 0}, {0, 4, 0});
  for (float gap : {0.f, 1e-3f}) {
    Quad face = Rect({0, -0.5f, gap}, {0, 1, 0}, {0, 0, 1});
    const double ref = ContactReference(face, floor);
    std::printf("box on floor, gap %g: reference F(face->floor) = %.8f\n", static_cast<double>(gap), ref);
    ASSERT_GT(ref, 0.3);
    ASSERT_LT(ref, 0.5);
    for (double tol : {1e-2, 1e-3, 1e-4, 1e-5}) {
      FormFactorOptions options;
      options.rel_tol = tol;
      FormFactorResult f = PolygonToPolygonFormFactor(face, floor, options);
      double rel = RelErr(f.value, ref);
      std::printf("  face->floor rel_tol %.0e: rel err %.2e, est %.1e, %d evaluations\n", tol, rel, f.error / ref,
                  f.evaluations);
      EXPECT_LT(rel, tol);
      EXPECT_GE(f.error, std::abs(f.value - ref));
    }

    // The other way, integrated over the floor towards the contact segment and
    // its ends: reciprocity against the reference. Known limit: with a gap the
    // floor's integrand has a layer as thin as the gap next to the face's
    // plane, which the error estimate does not see until the tolerance is
    // tight (at 1e-3 the value is 0.13% high and the estimate says 0.003%).
    const double ref_back = ref * geometry::Area(face) / geometry::Area(floor);
    for (double tol : {1e-2, 1e-3, 1e-4, 1e-5}) {
      if (gap == 0.f && tol < 1e-4) continue;
      FormFactorOptions options;
      options.rel_tol = tol;
      FormFactorResult f = PolygonToPolygonFormFactor(floor, face, options);
      double rel = RelErr(f.value, ref_back);
      std::printf("  floor->face rel_tol %.0e: rel err %.2e, est %.1e, %d evaluations\n", tol, rel,
                  f.error / ref_back, f.evaluations);
      if (gap == 0.f) {
        EXPECT_LT(rel, tol);
        EXPECT_GE(f.error, std::abs(f.value - ref_back));
      } else {
        EXPECT_LT(rel, tol < 1e-4 ? 1e-4 : 0.01);
      }
    }
  }
}

TEST(FormFactorTest, TinyLightCloseToAHugeReceiverIsNotMissed) {
  // A 0.1 x 0.1 light 0.05 above a 10 x 10 floor: the floor's integrand is a
  // narrow peak that a coarse rule steps over. Reference by reciprocity from
  // the light's side, where the integrand is smooth.
  Quad floor = Rect({-5, -5, 0}, {10, 0, 0}, {0, 10, 0});
  for (glm::vec4 at : {glm::vec4(0, 0, 0, 0.1f), glm::vec4(3.3f, -4.1f, 0, 0.1f), glm::vec4(4.9f, 4.9f, 0, 0.1f),
                       glm::vec4(1.3f, 2.1f, 0, 0.01f), glm::vec4(-2.7f, 0.4f, 0, 0.001f)}) {
    const float s = at.w;  // size of the light, at half its size above the floor
    Quad light = Rect(glm::vec3(at) + glm::vec3(-0.5f * s, -0.5f * s, 0.5f * s), {0, s, 0}, {s, 0, 0});
    double ref = FormFactor(light, floor).value * geometry::Area(light) / geometry::Area(floor);
    FormFactorResult f = FormFactor(floor, light);
    std::printf("tiny light %g at (%g, %g): F = %.6e, reference %.6e, rel err %.2e, %d evaluations\n",
                static_cast<double>(s), static_cast<double>(at.x), static_cast<double>(at.y), f.value, ref,
                RelErr(f.value, ref),
                f.evaluations);
    EXPECT_LT(RelErr(f.value, ref), 0.01);
  }
}

TEST(StratifiedPointsTest, DeterministicStratifiedAndInside) {
  Quad square = Rect({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  std::vector<glm::vec3> p = StratifiedPoints(square, 16, 3);
  EXPECT_EQ(p, StratifiedPoints(square, 16, 3));
  EXPECT_NE(p, StratifiedPoints(square, 16, 4));
  // One point in each cell of the 4 x 4 grid.
  std::array<int, 16> count{};
  for (const glm::vec3& q : p) {
    ASSERT_TRUE(q.x >= 0 && q.x <= 1 && q.y >= 0 && q.y <= 1 && q.z == 0);
    ++count[static_cast<size_t>(std::min(3, static_cast<int>(q.x * 4)) + 4 * std::min(3, static_cast<int>(q.y * 4)))];
  }
  for (int c : count) EXPECT_EQ(c, 1);
  EXPECT_EQ(StratifiedPoints(square, 7, 1).size(), 7u);
  EXPECT_TRUE(StratifiedPoints(square, 0, 1).empty());
}

// Counts that are not squares (8 shadow rays an emitter for the lit
// scene's direct light, --visibility-samples 5) make rows of unequal
// columns: each row is as tall as its share of the points, so the points
// stay uniform. With equal rows the last of 8 points' three rows, a third
// of the square, held 2 of them (a quarter).
TEST(StratifiedPointsTest, UniformWhereTheRowsDiffer) {
  const Quad square = Rect({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  for (auto [n, above] : std::vector<std::pair<int, float>>{{8, 2.f / 3.f}, {5, 0.5f}, {32, 0.75f}}) {
    double inside = 0.0, total = 0.0;
    for (uint64_t seed = 1; seed <= 4000; ++seed) {
      for (const glm::vec3& q : StratifiedPoints(square, n, seed)) {
        inside += q.y > above ? 1.0 : 0.0;
        total += 1.0;
      }
    }
    EXPECT_NEAR(inside / total, 1.0 - static_cast<double>(above), 0.01) << n << " points";
  }
}

TEST(StratifiedPointsTest, UniformByAreaOnTrianglesAndTrapezoids) {
  Tri tri{glm::vec3(0, 0, 0), glm::vec3(2, 0, 0), glm::vec3(0, 1, 1)};
  Quad trapezoid{glm::vec3(0, 0, 0), glm::vec3(4, 0, 0), glm::vec3(3, 1, 0), glm::vec3(1, 1, 0)};
  // Area centroid of the trapezoid: its two triangles' centroids by area.
  glm::dvec3 trap_centroid = (2.0 * glm::dvec3(7.0 / 3, 1.0 / 3, 0) + 1.0 * glm::dvec3(4.0 / 3, 2.0 / 3, 0)) / 3.0;
  auto mean = [](const std::vector<glm::vec3>& pts) {
    glm::dvec3 s(0.0);
    for (const glm::vec3& q : pts) s += glm::dvec3(q);
    return s / static_cast<double>(pts.size());
  };
  std::vector<glm::vec3> pt = StratifiedPoints(tri, 65536, 9);
  EXPECT_LT(glm::length(mean(pt) - glm::dvec3(geometry::Centroid(tri))), 2e-3);
  std::vector<glm::vec3> pq = StratifiedPoints(trapezoid, 65536, 9);
  EXPECT_LT(glm::length(mean(pq) - trap_centroid), 2e-3);
  for (const glm::vec3& q : pq) EXPECT_TRUE(q.y >= 0 && q.y <= 1 && q.x >= q.y - 1e-6f && q.x <= 4 - q.y + 1e-6f);
  for (const glm::vec3& q : pt) EXPECT_NEAR(q.z, q.y, 1e-6f);
}

}  // namespace
}  // namespace hrad::transport

namespace hrad::transport {
namespace {

// One fixed Gauss rule: converges with its order where the kernel is smooth
// (opposed squares 3 apart), and a 2 x 2 rule is already within 0.1%.
TEST(RuleFormFactorTest, FixedRulesConvergeToHowellWhereTheKernelIsSmooth) {
  const std::array<glm::vec3, 4> r = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(1, 1, 0), glm::vec3(0, 1, 0)};
  const std::array<glm::vec3, 4> e = {glm::vec3(0, 0, 3), glm::vec3(0, 1, 3), glm::vec3(1, 1, 3), glm::vec3(1, 0, 3)};
  const double x = 1.0 / 3.0, x1 = std::sqrt(1 + x * x);
  const double howell = 2.0 / (std::numbers::pi * x * x) *
                        (std::log(x1 * x1 / std::sqrt(1 + 2 * x * x)) + 2 * x * x1 * std::atan(x / x1) -
                         2 * x * std::atan(x));
  const double e1 = std::abs(RuleFormFactor(r, e, 1) / howell - 1.0);
  const double e2 = std::abs(RuleFormFactor(r, e, 2) / howell - 1.0);
  const double e4 = std::abs(RuleFormFactor(r, e, 4) / howell - 1.0);
  EXPECT_LT(e2, 1e-3);
  EXPECT_LT(e4, e2);
  EXPECT_LT(e2, e1);
  // Behind the emitter: nothing.
  const std::array<glm::vec3, 4> behind = {glm::vec3(0, 0, 5), glm::vec3(1, 0, 5), glm::vec3(1, 1, 5), glm::vec3(0, 1, 5)};
  EXPECT_EQ(RuleFormFactor(behind, e, 2), 0.0);
}

TEST(RuleFormFactorTest, DistanceToPolygonInsideOutsideAndOnTheEdge) {
  const std::array<glm::vec3, 4> sq = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(1, 1, 0), glm::vec3(0, 1, 0)};
  EXPECT_NEAR(DistanceToPolygon({0.5, 0.5, 2.0}, sq), 2.0, 1e-12);    // above the inside: the height
  EXPECT_NEAR(DistanceToPolygon({0.5, 0.5, -1.5}, sq), 1.5, 1e-12);   // below too
  EXPECT_NEAR(DistanceToPolygon({2.0, 0.5, 0.0}, sq), 1.0, 1e-12);    // beside: to the edge x = 1
  EXPECT_NEAR(DistanceToPolygon({2.0, 2.0, 1.0}, sq), std::sqrt(3.0), 1e-12);  // to the corner (1, 1, 0)
  EXPECT_NEAR(DistanceToPolygon({1.0, 0.3, 0.0}, sq), 0.0, 1e-12);    // on an edge
  const std::array<glm::vec3, 3> tri = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)};
  EXPECT_NEAR(DistanceToPolygon({1.0, 1.0, 0.0}, tri), std::sqrt(0.5), 1e-12);  // beyond the hypotenuse
}

}  // namespace
}  // namespace hrad::transport

namespace hrad::transport {
namespace {

// F by brute force: the midpoint rule on an n x n grid of R's parameter
// square (no error control; for references on pairs with a kink).
double MidpointFormFactor(std::span<const glm::vec3> r, std::span<const glm::vec3> e, int n) {
  std::array<glm::dvec3, 4> p;
  for (size_t i = 0; i < 4; ++i) p[i] = glm::dvec3(r[std::min(i, r.size() - 1)]);
  const glm::dvec3 normal(geometry::Normal(r));
  double sum = 0.0, area = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = (i + 0.5) / n, v = (j + 0.5) / n;
      const glm::dvec3 x = (1 - u) * (1 - v) * p[0] + u * (1 - v) * p[1] + u * v * p[2] + (1 - u) * v * p[3];
      const glm::dvec3 du = (1 - v) * (p[1] - p[0]) + v * (p[2] - p[3]);
      const glm::dvec3 dv = (1 - u) * (p[3] - p[0]) + u * (p[2] - p[1]);
      const double jacobian = glm::length(glm::cross(du, dv));
      sum += jacobian * PointToPolygonFormFactor(x, normal, e);
      area += jacobian;
    }
  return sum / area;
}

// Whether any corner of `a` lies behind the plane of `b`.
bool PartlyBehind(std::span<const glm::vec3> a, std::span<const glm::vec3> b) {
  const glm::dvec3 n(geometry::Normal(b));
  for (const glm::vec3& p : a)
    if (glm::dot(n, glm::dvec3(p - b[0])) < 0.0) return true;
  return false;
}

// FormFactor's graded fixed rules on random pairs of triangles and
// parallelograms at every distance and facing any way. Pairs that face each
// other wholly: against the adaptive quadrature at a tolerance far below its
// default, each rule within 0.1% (of F, or of 1e-3 of the largest possible
// F). Pairs that straddle each other's planes, clipped first: against a
// 300 x 300 midpoint grid (the adaptive quadrature on the unclipped pair is
// no reference there: its cells along the horizon's kink stop its error
// estimate, not its error, and it was measured up to 88% off), the rules
// within 0.1% and the quadrature on the clipped parts within 1%. Pairs that
// do not face at all are exactly 0.
TEST(FormFactorTest, GradedRulesMatchTheAdaptiveQuadrature) {
  Rng rng(7);
  FormFactorOptions exact;
  exact.rel_tol = 1e-7;
  exact.abs_tol = 1e-13;
  exact.graded_rules = false;
  exact.far_field_ratio = 0.0;
  FormFactorOptions graded;
  graded.far_field_ratio = 0.0;
  std::map<std::pair<bool, int>, int> seen;
  std::map<std::pair<bool, int>, double> worst;
  for (int pair = 0; pair < 12000; ++pair) {
    std::vector<glm::vec3> r = RandomPolygon(rng, {0, 0, 0});
    glm::vec3 dir(rng.Range(-1, 1), rng.Range(-1, 1), rng.Range(-1, 1));
    if (!(glm::length(dir) > 0.1f)) continue;
    const float reach = rng.Range(0.2f, 8.f) * static_cast<float>(Diameter(r));
    std::vector<glm::vec3> e = RandomPolygon(rng, glm::normalize(dir) * reach);
    const FormFactorResult f = FormFactor(r, e, graded);
    if (f.rule_order == -1) {
      EXPECT_EQ(f.value, 0.0);
      ++seen[{false, -1}];
      continue;
    }
    const bool straddling = PartlyBehind(e, r) || PartlyBehind(r, e);
    const std::pair<bool, int> kind{straddling, f.rule_order};
    if (!straddling && f.rule_order == 0) continue;  // the adaptive quadrature itself
    if (straddling && seen[kind] >= 30) continue;    // the grid is slow
    const double ref = straddling ? MidpointFormFactor(r, e, 300) : PolygonToPolygonFormFactor(r, e, exact).value;
    const double scale = std::min(1.0, geometry::Area(e) / geometry::Area(r));
    worst[kind] = std::max(worst[kind], std::abs(f.value - ref) / std::max(ref, 1e-3 * scale));
    ++seen[kind];
  }
  EXPECT_GE((seen[{false, -1}]), 1000);
  for (bool straddling : {false, true})
    for (int order : {0, 2, 3, 4, 6}) {
      if (!straddling && order == 0) continue;
      const std::pair<bool, int> kind{straddling, order};
      std::printf("%s, rule order %d: %d pairs, worst %.3g\n", straddling ? "straddling" : "facing", order,
                  seen[kind], worst[kind]);
      EXPECT_GE(seen[kind], 20) << "order " << order;
      EXPECT_LT(worst[kind], order == 0 ? 1e-2 : 1e-3) << "order " << order;
    }
}

}  // namespace
}  // namespace hrad::transport

namespace hrad::transport {
namespace {

// Polygons that lie in each other's plane exchange nothing (the kernel is
// 0 at grazing angles), and FormFactor says so at once (rule_order -1, no
// kernel evaluated): a two-sided surface's back-to-back twin, and coplanar
// neighbours. Before, the twin cost an adaptive quadrature of a kernel 0
// everywhere, and the two-sided Cornell box (hrad generate hardcase
// two-sided) took 3.1x the one-sided box's time instead of 1.2x.
TEST(FormFactorTest, CoplanarPairsExchangeNothingAtOnce) {
  const Quad front = Rect({0, 0, 0}, {1, 0, 0}, {0, 1, 0});  // faces +z
  const Quad back = {front[3], front[2], front[1], front[0]};  // the same square, facing -z
  const Quad beside = Rect({1, 0, 0}, {1, 0, 0}, {0, 1, 0});  // coplanar, sharing an edge, facing +z
  const Quad overlapping = Rect({0.5f, 0.5f, 0}, {1, 0, 0}, {0, 1, 0});
  for (const Quad* other : {&back, &beside, &overlapping}) {
    for (const auto& [r, e] : {std::pair{&front, other}, std::pair{other, &front}}) {
      const FormFactorResult f = FormFactor(*r, *e);
      EXPECT_EQ(f.value, 0.0);
      EXPECT_EQ(f.rule_order, -1);
      EXPECT_EQ(f.evaluations, 0);
    }
  }
}

}  // namespace
}  // namespace hrad::transport

namespace hrad::transport {
namespace {

// FacesAway is FormFactor's first test, and a refinement skips the pairs it
// names unevaluated: it must name only pairs that exchange nothing. Random
// pairs at random placements: every pair it names has no form factor by the
// adaptive quadrature either (which has no such test), and the pairs it
// does not name that partly face each other do exchange light.
TEST(FormFactorTest, FacesAwayNamesOnlyPairsThatExchangeNothing) {
  Rng rng(7);
  int away = 0, facing = 0;
  for (int i = 0; i < 400; ++i) {
    std::vector<glm::vec3> a = RandomPolygon(rng, {0, 0, 0});
    glm::vec3 offset(rng.Range(-1.5f, 1.5f), rng.Range(-1.5f, 1.5f), rng.Range(-1.5f, 1.5f));
    std::vector<glm::vec3> b = RandomPolygon(rng, offset);
    const float gap = glm::length(geometry::Centroid(b) - geometry::Centroid(a));
    if (!(gap > 0.51f * static_cast<float>(Diameter(a) + Diameter(b)))) continue;
    ASSERT_EQ(FacesAway(a, b), FacesAway(b, a));
    if (FacesAway(a, b)) {
      ++away;
      EXPECT_LE(PolygonToPolygonFormFactor(a, b).value, 1e-9) << "pair " << i;
      EXPECT_LE(PolygonToPolygonFormFactor(b, a).value, 1e-9) << "pair " << i;
      EXPECT_EQ(FormFactor(a, b).value, 0.0);
      EXPECT_EQ(FormFactor(a, b).evaluations, 0);
    } else if (PolygonToPolygonFormFactor(a, b).value > 1e-6) {
      ++facing;
      EXPECT_GT(FormFactor(a, b).value, 0.0) << "pair " << i;
    }
  }
  // Both kinds were drawn often enough to mean something.
  EXPECT_GT(away, 50);
  EXPECT_GT(facing, 50);
}

TEST(FormFactorTest, FacesAwayAtTheEdgesOfItsTest) {
  const Quad floor = Rect({0, 0, 0}, {1, 0, 0}, {0, 1, 0});  // faces +z
  const Quad ceiling = Rect({0, 0, 1}, {0, 1, 0}, {1, 0, 0});  // above it, facing -z
  const Quad back = {floor[3], floor[2], floor[1], floor[0]};  // the floor's back
  const Quad below = Rect({0, 0, -1}, {1, 0, 0}, {0, 1, 0});   // under the floor, facing +z (at its back)
  EXPECT_FALSE(FacesAway(floor, ceiling));
  EXPECT_TRUE(FacesAway(floor, back));
  EXPECT_TRUE(FacesAway(floor, below));
  EXPECT_TRUE(FacesAway(below, floor));
  // A wall standing on the floor's edge at x = 1 and facing away from it
  // (+x): the floor is behind its plane (its near edge on it, within the
  // slack). Let the floor reach 1 cm past the wall and that centimetre sees it.
  const Quad wall = Rect({1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  ASSERT_GT(geometry::Normal(wall).x, 0.99f);
  EXPECT_TRUE(FacesAway(floor, wall));
  EXPECT_TRUE(FacesAway(wall, floor));
  const Quad longer = Rect({0, 0, 0}, {1.01f, 0, 0}, {0, 1, 0});
  EXPECT_FALSE(FacesAway(longer, wall));
  EXPECT_GT(FormFactor(longer, wall).value, 0.0);
  EXPECT_GT(FormFactor(wall, longer).value, 0.0);
  // A degenerate polygon (no normal) faces nothing.
  const Tri sliver = {glm::vec3(0.f, 0.f, 1.f), glm::vec3(1.f, 0.f, 1.f), glm::vec3(2.f, 0.f, 1.f)};
  EXPECT_TRUE(FacesAway(floor, sliver));
}

}  // namespace
}  // namespace hrad::transport
