#include "transport/form_factor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "transport/contour_form_factor.h"
#include "transport/gauss_legendre.h"
#include "util/angle.h"
#include "util/check.h"
#include "util/random.h"

namespace hrad::transport {

namespace {

constexpr double kInv2Pi = 0.5 * std::numbers::inv_pi;

// An emitter prepared once for many kernel evaluations.
struct Emitter {
  std::span<const glm::vec3> corners;
  glm::dvec3 normal{0.0};
  glm::dvec3 centroid{0.0};
  double diameter = 0.0;
  double radius = 0.0;  // of the bounding sphere about the centroid
};

Emitter PrepareEmitter(std::span<const glm::vec3> corners) {
  Emitter e;
  e.corners = corners;
  if (corners.size() < 3) return e;
  e.normal = glm::dvec3(geometry::Normal(corners));
  e.centroid = glm::dvec3(geometry::Centroid(corners));
  e.diameter = Diameter(corners);
  for (const glm::vec3& c : corners) e.radius = std::max(e.radius, glm::length(glm::dvec3(c) - e.centroid));
  return e;
}

// One edge of the contour, from r_a to r_b (both relative to x):
// angle(r_a, r_b) times the cosine between n and the normal of their plane.
double EdgeTerm(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& n) {
  const glm::dvec3 c = glm::cross(b, a);
  const double len2 = glm::dot(c, c);
  // Degenerate edge (zero or collinear ends: |c| <= 1e-12 |a| |b|, compared
  // squared): no area swept. With x off the emitter's plane the ends cannot
  // be opposite, so dropping the term is the limit; opposite ends mean x is
  // on the edge within rounding, where the term has no limit and dropping it
  // keeps the sum bounded.
  if (!(len2 > 1e-24 * (glm::dot(a, a) * glm::dot(b, b)))) return 0.0;
  const double len = std::sqrt(len2);
  return AngleFromSinCos(len, glm::dot(a, b)) * glm::dot(n, c) / len;
}

double Kernel(const Emitter& e, const glm::dvec3& x, const glm::dvec3& n) {
  // Front side only: x must be strictly in front of the emitter's plane.
  if (e.corners.size() < 3 || !(e.diameter > 0.0)) return 0.0;
  double height = glm::dot(e.normal, x - e.centroid);
  if (!(height > 1e-12 * (e.diameter + glm::length(x - e.centroid)))) return 0.0;

  // Clip to n . (p - x) >= 0 (Sutherland-Hodgman) and sum the clipped contour's
  // edges as its vertices stream out.
  glm::dvec3 first(0.0), prev(0.0);
  bool started = false;
  double sum = 0.0;
  auto emit = [&](const glm::dvec3& r) {
    if (started)
      sum += EdgeTerm(prev, r, n);
    else
      first = r, started = true;
    prev = r;
  };
  glm::dvec3 a = glm::dvec3(e.corners.back()) - x;
  double da = glm::dot(n, a);
  for (const glm::vec3& corner : e.corners) {
    glm::dvec3 b = glm::dvec3(corner) - x;
    double db = glm::dot(n, b);
    if ((da >= 0.0) != (db >= 0.0)) emit(a + (da / (da - db)) * (b - a));
    if (db >= 0.0) emit(b);
    a = b;
    da = db;
  }
  if (started) sum += EdgeTerm(prev, first, n);

  double f = sum * kInv2Pi;
  return std::isfinite(f) ? std::clamp(f, 0.0, 1.0) : 0.0;
}

constexpr int kMaxOrder = kMaxGaussOrder;

// Receiver: the bilinear map of the unit square onto its corners (a triangle
// repeats its last corner), with the area element of the map.
struct ReceiverMap {
  std::array<glm::dvec3, 4> p;
  glm::dvec3 normal;

  glm::dvec3 Point(double u, double v) const {
    return (1.0 - u) * (1.0 - v) * p[0] + u * (1.0 - v) * p[1] + u * v * p[2] + (1.0 - u) * v * p[3];
  }
  // Bounding sphere of the image of the cell [u0, u0 + h] x [v0, v0 + h].
  void Bound(double u0, double v0, double h, glm::dvec3* centre, double* radius) const {
    *centre = Point(u0 + 0.5 * h, v0 + 0.5 * h);
    *radius = 0.0;
    for (int q = 0; q < 4; ++q)
      *radius = std::max(*radius, glm::length(Point(u0 + h * (q & 1), v0 + h * (q >> 1)) - *centre));
  }
  double Jacobian(double u, double v) const {
    glm::dvec3 du = (1.0 - v) * (p[1] - p[0]) + v * (p[2] - p[3]);
    glm::dvec3 dv = (1.0 - u) * (p[3] - p[0]) + u * (p[2] - p[1]);
    return glm::length(glm::cross(du, dv));
  }
};

// A square cell [u0, u0 + h] x [v0, v0 + h] of the parameter square with the
// rule's value on it (`coarse`) and on its four children (`kids`).
struct Cell {
  double u0, v0, h;
  int depth;
  double coarse;
  std::array<double, 4> kids;
  double Fine() const { return kids[0] + kids[1] + kids[2] + kids[3]; }
  double Error() const { return std::abs(Fine() - coarse); }
};

class Integrator {
 public:
  Integrator(const ReceiverMap& r, const Emitter& e, int order) : r_(r), e_(e), rule_(Gauss(order)), order_(order) {}

  // Integral of the kernel times the area element over one cell, by the
  // quadrature's rule or by the Gauss rule of another order.
  double Rule(double u0, double v0, double h) { return RuleOfOrder(u0, v0, h, rule_, order_); }
  double Rule(double u0, double v0, double h, int order) { return RuleOfOrder(u0, v0, h, Gauss(order), order); }

  Cell MakeCell(double u0, double v0, double h, int depth, double coarse) {
    double k = 0.5 * h;
    return Cell{u0, v0, h, depth, coarse,
                {Rule(u0, v0, k), Rule(u0 + k, v0, k), Rule(u0, v0 + k, k), Rule(u0 + k, v0 + k, k)}};
  }

  int evaluations() const { return evaluations_; }
  int SplitCost() const { return 16 * order_ * order_; }

 private:
  double RuleOfOrder(double u0, double v0, double h, const GaussRule& rule, int order) {
    double s = 0.0;
    for (int i = 0; i < order; ++i) {
      double u = u0 + h * rule.t[i];
      double row = 0.0;
      for (int j = 0; j < order; ++j) {
        double v = v0 + h * rule.t[j];
        row += rule.w[j] * Kernel(e_, r_.Point(u, v), r_.normal) * r_.Jacobian(u, v);
      }
      s += rule.w[i] * row;
    }
    evaluations_ += order * order;
    return s * h * h;
  }

  const ReceiverMap& r_;
  const Emitter& e_;
  const GaussRule& rule_;
  int order_;
  int evaluations_ = 0;
};

}  // namespace

double Diameter(std::span<const glm::vec3> polygon) {
  double d2 = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i)
    for (size_t j = i + 1; j < polygon.size(); ++j) {
      glm::dvec3 v = glm::dvec3(polygon[i]) - glm::dvec3(polygon[j]);
      d2 = std::max(d2, glm::dot(v, v));
    }
  return std::sqrt(d2);
}

double PointToPolygonFormFactor(const glm::dvec3& x, const glm::dvec3& n, std::span<const glm::vec3> polygon) {
  return Kernel(PrepareEmitter(polygon), x, n);
}

void PointToPolygonFormFactors(std::span<const glm::dvec3> xs, const glm::dvec3& n, std::span<const glm::vec3> polygon,
                               std::span<double> out) {
  HRAD_CHECK(out.size() == xs.size());
  const Emitter e = PrepareEmitter(polygon);
  for (size_t i = 0; i < xs.size(); ++i) out[i] = Kernel(e, xs[i], n);
}

double PointToDiskFormFactor(const glm::dvec3& x, const glm::dvec3& n, const glm::dvec3& c, const glm::dvec3& nc,
                             double area) {
  glm::dvec3 v = c - x;
  double d2 = glm::dot(v, v);
  if (!(d2 > 0.0) || !(area > 0.0)) return 0.0;
  double d = std::sqrt(d2);
  double cos_x = glm::dot(n, v) / d;
  double cos_c = -glm::dot(nc, v) / d;
  if (!(cos_x > 0.0) || !(cos_c > 0.0)) return 0.0;
  double f = cos_x * cos_c * area / (std::numbers::pi * d2 + area);
  return std::isfinite(f) ? std::min(f, 1.0) : 0.0;
}

double FarFieldFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter) {
  if (receiver.size() < 3 || emitter.size() < 3) return 0.0;
  return PointToDiskFormFactor(glm::dvec3(geometry::Centroid(receiver)), glm::dvec3(geometry::Normal(receiver)),
                               glm::dvec3(geometry::Centroid(emitter)), glm::dvec3(geometry::Normal(emitter)),
                               geometry::Area(emitter));
}

double RuleFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter, int order) {
  HRAD_CHECK(receiver.size() == 3 || receiver.size() == 4);
  const double area = geometry::Area(receiver);
  if (!(area > 0.0) || emitter.size() < 3) return 0.0;
  ReceiverMap map;
  for (size_t i = 0; i < 4; ++i) map.p[i] = glm::dvec3(receiver[std::min(i, receiver.size() - 1)]);
  map.normal = glm::dvec3(geometry::Normal(receiver));
  const Emitter e = PrepareEmitter(emitter);
  Integrator integrator(map, e, std::clamp(order, 1, kMaxOrder));
  return std::clamp(integrator.Rule(0.0, 0.0, 1.0) / area, 0.0, 1.0);
}

double DistanceToPolygon(const glm::dvec3& x, std::span<const glm::vec3> polygon) {
  if (polygon.empty()) return HUGE_VAL;
  const glm::dvec3 n(geometry::Normal(polygon));
  const glm::dvec3 p0(polygon[0]);
  const double height = glm::dot(x - p0, n);
  const glm::dvec3 q = x - height * n;  // x projected onto the plane
  bool inside = true;
  double edge = HUGE_VAL;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const glm::dvec3 a(polygon[i]), b(polygon[(i + 1) % polygon.size()]);
    if (glm::dot(glm::cross(b - a, q - a), n) < 0.0) inside = false;
    const glm::dvec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(x - a, ab) / len2, 0.0, 1.0) : 0.0;
    edge = std::min(edge, glm::length(x - (a + t * ab)));
  }
  return inside ? std::abs(height) : edge;
}

namespace {

// The adaptive quadrature. `facing`: every point of the receiver is in
// front of the emitter's plane and the emitter wholly in front of the
// receiver's (FormFactor's clipped pieces), so that the kernel has no
// horizon over it and a cell far from the emitter for its size takes the
// fixed rule GradedRuleOrder gives it, settled, with no error estimate
// and no children, as FormFactor's pieces do; otherwise every cell goes to
// the adaptive loop.
FormFactorResult AdaptiveQuadrature(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter,
                                    const FormFactorOptions& options, bool facing) {
  HRAD_CHECK(receiver.size() == 3 || receiver.size() == 4);
  FormFactorResult result;
  const double area = geometry::Area(receiver);
  if (!(area > 0.0) || emitter.size() < 3) return result;

  // Set up the receiver's map and the emitter.
  ReceiverMap map;
  for (size_t i = 0; i < 4; ++i) map.p[i] = glm::dvec3(receiver[std::min(i, receiver.size() - 1)]);
  map.normal = glm::dvec3(geometry::Normal(receiver));
  const Emitter e = PrepareEmitter(emitter);
  Integrator integrator(map, e, std::clamp(options.order, 1, kMaxOrder));

  // Split the square, before any evaluation, until no cell is larger than
  // both the emitter and its gap to the emitter: a rule on a cell can step
  // over the narrow peak of a small emitter close by.
  std::vector<Cell> heap;
  auto less_error = [](const Cell& a, const Cell& b) { return a.Error() < b.Error(); };
  struct Square {
    double u0, v0, h;
    int depth;
  };
  std::vector<Square> pending{{0.0, 0.0, 1.0, 0}};
  double settled = 0.0;  // F times area over the cells settled by a fixed rule
  while (!pending.empty()) {
    Square sq = pending.back();
    pending.pop_back();
    glm::dvec3 centre;
    double radius;
    map.Bound(sq.u0, sq.v0, sq.h, &centre, &radius);
    double gap = glm::length(centre - e.centroid) - radius - e.radius;
    if (sq.depth < options.max_depth && 2.0 * radius > 4.0 * std::max(gap, e.diameter)) {
      double k = 0.5 * sq.h;
      for (int q = 0; q < 4; ++q) pending.push_back({sq.u0 + k * (q & 1), sq.v0 + k * (q >> 1), k, sq.depth + 1});
      continue;
    }
    // (The gap between bounding spheres is at most the distance from the
    // cell's centre to the emitter less the cell's radius: a higher order
    // than the pieces' own test would give, never a lower one.)
    const int settled_order = facing && radius > 0.0 ? GradedRuleOrder(gap / (2.0 * radius)) : 0;
    if (settled_order > 0) {
      settled += integrator.Rule(sq.u0, sq.v0, sq.h, settled_order);
      continue;
    }
    heap.push_back(integrator.MakeCell(sq.u0, sq.v0, sq.h, sq.depth, integrator.Rule(sq.u0, sq.v0, sq.h)));
  }
  std::make_heap(heap.begin(), heap.end(), less_error);
  double total = 0.0, error = 0.0;
  for (const Cell& c : heap) total += c.Fine(), error += c.Error();
  // Cells at the depth limit, and those settled by a fixed rule above.
  double final_total = settled, final_error = 0.0;

  // Split the worst cell until the error estimate meets the tolerance; the
  // absolute part scales with the largest possible F_{R->E} = min(1, A_E / A_R).
  const double scale = std::min(area, geometry::Area(emitter));
  auto tolerance = [&](double value) { return std::max(options.rel_tol * std::abs(value), options.abs_tol * scale); };
  while (error > tolerance(total + final_total)) {
    if (heap.empty() || integrator.evaluations() + integrator.SplitCost() > options.max_evaluations) break;
    std::pop_heap(heap.begin(), heap.end(), less_error);
    Cell worst = heap.back();
    heap.pop_back();
    total -= worst.Fine();
    error -= worst.Error();
    if (worst.depth >= options.max_depth) {
      final_total += worst.Fine();
      final_error += worst.Error();
      continue;
    }
    double k = 0.5 * worst.h;
    for (int q = 0; q < 4; ++q) {
      Cell child = integrator.MakeCell(worst.u0 + k * (q & 1), worst.v0 + k * (q >> 1), k, worst.depth + 1,
                                       worst.kids[static_cast<size_t>(q)]);
      total += child.Fine();
      error += child.Error();
      heap.push_back(child);
      std::push_heap(heap.begin(), heap.end(), less_error);
    }
  }

  // Sum afresh (the running sums drift by rounding) and normalise by the area.
  double sum = final_total, err = final_error;
  for (const Cell& c : heap) sum += c.Fine(), err += c.Error();
  result.value = std::clamp(sum / area, 0.0, 1.0);
  result.error = err / area;
  result.converged = err <= tolerance(sum);
  result.evaluations = integrator.evaluations();
  return result;
}

}  // namespace

FormFactorResult PolygonToPolygonFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter,
                                            const FormFactorOptions& options) {
  return AdaptiveQuadrature(receiver, emitter, options, false);
}

namespace {

// The part of a convex polygon on the front of the plane through `o` with
// normal `n` (corners within `slack` of the plane count as on it), by
// Sutherland-Hodgman; up to one corner more than the input. A polygon that
// lies in the plane (no corner in front) keeps nothing: it is seen, and
// sees, only at grazing angles, where the kernel is 0 (coplanar
// neighbours; a two-sided surface's back-to-back twin, which before cost an
// adaptive quadrature of a kernel that is 0 everywhere).
struct Clipped {
  std::array<glm::vec3, 8> corners;
  size_t count = 0;
  std::span<const glm::vec3> span() const { return {corners.data(), count}; }
};

Clipped ClipToFront(std::span<const glm::vec3> polygon, const glm::dvec3& n, const glm::dvec3& o, double slack) {
  Clipped out;
  auto side = [&](const glm::vec3& p) {
    const double d = glm::dot(n, glm::dvec3(p) - o);
    return std::abs(d) <= slack ? 0.0 : d;
  };
  glm::vec3 a = polygon.back();
  double da = side(a);
  bool in_front = false;
  for (const glm::vec3& b : polygon) {
    const double db = side(b);
    if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0))
      out.corners[out.count++] = glm::vec3(glm::dvec3(a) + (da / (da - db)) * (glm::dvec3(b) - glm::dvec3(a)));
    if (db >= 0.0) out.corners[out.count++] = b;
    in_front = in_front || db > 0.0;
    a = b;
    da = db;
  }
  if (!in_front) out.count = 0;
  return out;
}

// F times area over the pieces of R' against E' (both clipped to each
// other's front): each piece takes the fixed rule its gap allows; a piece
// too near for one is halved across its longest extent while it is
// elongated (diameter^2 > 4 area) and more than twice as long as E' (a 1 cm
// x 6 m skirting strip touched by a 2 cm door frame would otherwise send
// the quadrature's cells, elongated like the strip, to its depth limit; one
// touched along its length needs no halving: its cells lie along the
// contact), and the adaptive quadrature runs on what is left near.
class ReceiverPieces {
 public:
  ReceiverPieces(std::span<const glm::vec3> emitter, const FormFactorOptions& options)
      : emitter_(emitter), options_(options) {
    const double d = Diameter(emitter);
    emitter_diameter2_ = d * d;
  }

  // Whether any piece needed the adaptive quadrature or the contour integral.
  bool used_quadrature() const { return used_quadrature_ || used_contour_; }

  // REQUIRES: piece is convex and planar with 3 to 8 corners.
  double Integrate(std::span<const glm::vec3> piece, int depth, FormFactorResult& result) {
    const double area = geometry::Area(piece);
    if (!(area > 0.0)) return 0.0;
    const glm::dvec3 centre(geometry::Centroid(piece));
    double radius = 0.0, diameter2 = 0.0;
    size_t far_a = 0, far_b = 0;
    for (size_t i = 0; i < piece.size(); ++i) {
      radius = std::max(radius, glm::length(glm::dvec3(piece[i]) - centre));
      for (size_t j = i + 1; j < piece.size(); ++j) {
        const glm::dvec3 d = glm::dvec3(piece[i]) - glm::dvec3(piece[j]);
        if (glm::dot(d, d) > diameter2) diameter2 = glm::dot(d, d), far_a = i, far_b = j;
      }
    }
    const double gap = (DistanceToPolygon(centre, emitter_) - radius) / std::sqrt(diameter2);
    const int order = GradedRuleOrder(gap);
    if (order > 0) {
      result.rule_order = std::max(result.rule_order, order);
      return OverFan(piece, [&](std::span<const glm::vec3> p) {
        result.evaluations += order * order;
        return RuleFormFactor(p, emitter_, order);
      });
    }
    if (options_.contour_near_field) {
      // Exact for the piece against E' (both face each other wholly), at any
      // shape: no halving. Its edge integrals counted as point kernels (a
      // point kernel is an edge term per corner of E', four for a quad).
      used_contour_ = true;
      const ContourFormFactorResult c = ContourFormFactor(piece, emitter_);
      result.evaluations += (c.evaluations + 3) / 4;
      result.error += c.error * area;
      return c.value * area;
    }
    if (diameter2 > 4.0 * area && diameter2 > 4.0 * emitter_diameter2_ && depth < kMaxDepth && piece.size() < 8) {
      // Halve across the diameter, at its middle.
      const glm::dvec3 a(piece[far_a]), b(piece[far_b]);
      const glm::dvec3 axis = glm::normalize(b - a), middle = 0.5 * (a + b);
      const double slack = 1e-9 * std::sqrt(diameter2);
      const Clipped lo = ClipToFront(piece, -axis, middle, slack), hi = ClipToFront(piece, axis, middle, slack);
      double sum = 0.0;
      if (lo.count >= 3) sum += Integrate(lo.span(), depth + 1, result);
      if (hi.count >= 3) sum += Integrate(hi.span(), depth + 1, result);
      return sum;
    }
    used_quadrature_ = true;
    return OverFan(piece, [&](std::span<const glm::vec3> p) {
      // The pieces share the one evaluation limit.
      FormFactorOptions capped = options_;
      capped.max_evaluations = std::max(options_.max_evaluations - result.evaluations, 0);
      const FormFactorResult q = AdaptiveQuadrature(p, emitter_, capped, true);
      result.evaluations += q.evaluations;
      result.error += q.error * geometry::Area(p);
      result.converged = result.converged && q.converged;
      return q.value;
    });
  }

 private:
  static constexpr int kMaxDepth = 24;

  // F times area over a convex polygon: itself if it has 3 or 4 corners,
  // else a fan of triangles from its first corner.
  template <typename F>
  static double OverFan(std::span<const glm::vec3> piece, F&& form_factor) {
    if (piece.size() <= 4) return form_factor(piece) * geometry::Area(piece);
    double sum = 0.0;
    for (size_t k = 1; k + 1 < piece.size(); ++k) {
      const std::array<glm::vec3, 3> tri = {piece[0], piece[k], piece[k + 1]};
      sum += form_factor(std::span<const glm::vec3>(tri)) * geometry::Area(tri);
    }
    return sum;
  }

  std::span<const glm::vec3> emitter_;
  const FormFactorOptions& options_;
  double emitter_diameter2_ = 0.0;
  bool used_quadrature_ = false;
  bool used_contour_ = false;
};

}  // namespace

int GradedRuleOrder(double gap) {
  if (gap > 3.5) return 2;
  if (gap > 1.0) return 3;
  if (gap > 0.25) return 4;
  if (gap > 0.1) return 6;
  return 0;
}

namespace {

// Whether some corner of `polygon` lies in front of the plane through `o`
// of normal `n` by more than `slack` (ClipToFront's test of a corner).
bool AnyInFront(std::span<const glm::vec3> polygon, const glm::dvec3& n, const glm::dvec3& o, double slack) {
  for (const glm::vec3& p : polygon)
    if (glm::dot(n, glm::dvec3(p) - o) > slack) return true;
  return false;
}

bool FacesAwayWithin(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter, double size) {
  if (receiver.size() < 3 || emitter.size() < 3) return true;
  const double slack = 1e-6 * size;
  return !AnyInFront(emitter, glm::dvec3(geometry::Normal(receiver)), glm::dvec3(receiver[0]), slack) ||
         !AnyInFront(receiver, glm::dvec3(geometry::Normal(emitter)), glm::dvec3(emitter[0]), slack);
}

}  // namespace

bool FacesAway(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter) {
  return FacesAwayWithin(receiver, emitter, std::max(Diameter(receiver), Diameter(emitter)));
}

FormFactorResult FormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter,
                            const FormFactorOptions& options) {
  // The larger diameter, found once for the facing and far-field tests and the clip's slack.
  const double size = std::max(Diameter(receiver), Diameter(emitter));
  // Nothing of one in front of the other (FacesAway): exactly 0 on every
  // path below, the far field's too (its centroids could have left a
  // sliver of the slack as a tiny value).
  if (FacesAwayWithin(receiver, emitter, size)) {
    FormFactorResult none;
    none.rule_order = -1;
    return none;
  }
  if (options.far_field_ratio > 0.0 && receiver.size() >= 3 && emitter.size() >= 3) {
    double d = glm::length(glm::dvec3(geometry::Centroid(emitter)) - glm::dvec3(geometry::Centroid(receiver)));
    if (d > options.far_field_ratio * size) {
      FormFactorResult r;
      r.value = FarFieldFormFactor(receiver, emitter);
      r.error = r.value * (size / d) * (size / d);
      r.far_field = true;
      return r;
    }
  }
  // (Clipping adds at most a corner, and Clipped holds eight.)
  if (options.graded_rules && (receiver.size() == 3 || receiver.size() == 4) && emitter.size() >= 3 &&
      emitter.size() < 8) {
    // A point of R sees only the part of E in front of R's plane (the same
    // part for every point of R), and only the points of R in front of E's
    // plane see E at all. With both clipped so, the kernel is smooth over R'
    // away from E': no horizon crosses either.
    const double slack = 1e-6 * size;
    const Clipped e = ClipToFront(emitter, glm::dvec3(geometry::Normal(receiver)), glm::dvec3(receiver[0]), slack);
    const Clipped r = ClipToFront(receiver, glm::dvec3(geometry::Normal(emitter)), glm::dvec3(emitter[0]), slack);
    const double area_r = geometry::Area(receiver);
    // (A part of R below 1e-9 of it is a sliver left by rounding.)
    if (e.count < 3 || r.count < 3 || !(geometry::Area(e.span()) > 0.0) || !(area_r > 0.0) ||
        !(geometry::Area(r.span()) > 1e-9 * area_r)) {
      FormFactorResult none;
      none.rule_order = -1;  // nothing faces: exactly 0
      return none;
    }
    FormFactorResult result;
    ReceiverPieces pieces(e.span(), options);
    const double sum = pieces.Integrate(r.span(), 0, result);
    if (pieces.used_quadrature()) result.rule_order = 0;  // the rules' order only where no piece needed more
    result.value = std::clamp(sum / area_r, 0.0, 1.0);
    result.error /= area_r;
    return result;
  }
  return PolygonToPolygonFormFactor(receiver, emitter, options);
}

void StratifiedSquare(Rng& rng, std::span<glm::dvec2> out) {
  const size_t n = out.size();
  if (n == 0) return;
  const size_t rows = std::max<size_t>(1, static_cast<size_t>(std::lround(std::sqrt(static_cast<double>(n)))));
  const bool equal_rows = n % rows == 0;
  double v0 = 0.0;  // the row's bottom where the rows differ
  size_t k = 0;
  for (size_t j = 0; j < rows; ++j) {
    const size_t cols = n / rows + (j < n % rows ? 1 : 0);
    const double height = static_cast<double>(cols) / static_cast<double>(n);
    for (size_t i = 0; i < cols; ++i, ++k) {
      const double u = (static_cast<double>(i) + rng.UniformDouble()) / static_cast<double>(cols);
      const double r = rng.UniformDouble();
      const double v = equal_rows ? (static_cast<double>(j) + r) / static_cast<double>(rows) : v0 + height * r;
      out[k] = {u, v};
    }
    v0 += height;
  }
}

void StratifiedPoints(std::span<const glm::vec3> polygon, uint64_t seed, std::span<glm::vec3> out) {
  HRAD_CHECK(polygon.size() == 3 || polygon.size() == 4);
  const size_t n = out.size();
  if (n == 0) return;
  const glm::dvec3 p0(polygon[0]), p1(polygon[1]), p2(polygon[2]);
  const glm::dvec3 p3(polygon[polygon.size() - 1]);

  // Choose the area-preserving map of the unit square.
  auto triangle = [](const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, double u, double v) {
    double su = std::sqrt(u);
    return (1.0 - su) * a + su * (1.0 - v) * b + su * v * c;
  };
  const bool is_quad = polygon.size() == 4;
  // (The diameter only where the corners do not close exactly: it is on
  // every link's visibility samples.)
  const double skew = is_quad ? glm::length(p0 + p2 - p1 - p3) : 0.0;
  const bool parallelogram = is_quad && (skew == 0.0 || skew <= 1e-6 * Diameter(polygon));
  const double a1 = 0.5 * glm::length(glm::cross(p1 - p0, p2 - p0));
  const double a2 = 0.5 * glm::length(glm::cross(p2 - p0, p3 - p0));
  const double split = a1 + a2 > 0.0 ? a1 / (a1 + a2) : 1.0;
  auto map = [&](double u, double v) -> glm::dvec3 {
    if (!is_quad) return triangle(p0, p1, p2, u, v);
    if (parallelogram) return p0 + u * (p1 - p0) + v * (p3 - p0);
    if (u < split) return triangle(p0, p1, p2, u / split, v);
    return triangle(p0, p2, p3, std::min((u - split) / (1.0 - split), 1.0), v);
  };

  // Strata of the unit square, one jittered point each, mapped.
  Rng rng(seed);
  std::array<glm::dvec2, 64> small;
  std::vector<glm::dvec2> large(n > small.size() ? n : 0);
  const std::span<glm::dvec2> uv = n <= small.size() ? std::span<glm::dvec2>(small.data(), n) : std::span<glm::dvec2>(large);
  StratifiedSquare(rng, uv);
  for (size_t k = 0; k < n; ++k) out[k] = glm::vec3(map(uv[k].x, uv[k].y));
}

std::vector<glm::vec3> StratifiedPoints(std::span<const glm::vec3> polygon, int n, uint64_t seed) {
  std::vector<glm::vec3> points(static_cast<size_t>(std::max(n, 0)));
  StratifiedPoints(polygon, seed, points);
  return points;
}

}  // namespace hrad::transport
