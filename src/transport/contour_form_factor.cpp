#include "transport/contour_form_factor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "transport/gauss_legendre.h"
#include "util/angle.h"

namespace hrad::transport {

namespace {

// h atan(v / h) for h >= 0 (0 at h = 0).
double HAtan(double v, double h) {
  if (!(h > 0.0)) return 0.0;
  const double a = AngleFromSinCos(std::abs(v), h);
  return h * (v < 0.0 ? -a : a);
}

// v ln(v^2 + h^2) with its limit 0 at v = h = 0.
double VLog(double v, double r2) { return v == 0.0 ? 0.0 : v * std::log(r2); }

// G(v) = integral of ln sqrt(v^2 + h^2) dv: the inner edge's closed form.
double G(double v, double h) { return 0.5 * VLog(v, v * v + h * h) - v + HAtan(v, h); }

// H(z) = integral of G(z) dz: the double integral's antiderivative for two
// parallel lines at distance h, z the offset along them.
double H(double z, double h) {
  const double r2 = z * z + h * h;
  const double log_term = r2 > 0.0 ? 0.25 * (z * z - h * h) * std::log(r2) : 0.0;
  return log_term - 0.75 * z * z + z * HAtan(z, h);
}

struct Edge {
  glm::dvec3 start;
  glm::dvec3 dir;  // unit
  double length;
};

// The edges of a polygon in the frame (p - origin) / scale, degenerate ones dropped.
int EdgesOf(std::span<const glm::vec3> polygon, const glm::dvec3& origin, double scale, std::array<Edge, 8>& out) {
  int n = 0;
  for (size_t k = 0; k < polygon.size() && n < 8; ++k) {
    const glm::dvec3 a = (glm::dvec3(polygon[k]) - origin) / scale;
    const glm::dvec3 b = (glm::dvec3(polygon[(k + 1) % polygon.size()]) - origin) / scale;
    const double len = glm::length(b - a);
    if (!(len > 1e-12)) continue;
    out[static_cast<size_t>(n++)] = {a, (b - a) / len, len};
  }
  return n;
}

double DistanceToSegment(const glm::dvec3& x, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  const double t = len2 > 0.0 ? std::clamp(glm::dot(x - a, ab) / len2, 0.0, 1.0) : 0.0;
  return glm::length(x - (a + t * ab));
}

// The integral over the outer edge of the closed-form integral over the
// inner one, by Gauss rules on pieces of the outer edge graded towards the
// points where the integrand is not smooth.
class SkewPair {
 public:
  SkewPair(const Edge& outer, const Edge& inner, int* evaluations)
      : outer_(outer), inner_(inner), evaluations_(evaluations) {
    singular_[0] = inner.start;
    singular_[1] = inner.start + inner.length * inner.dir;
    singular_count_ = 2;
    // The inner line's closest approach to the outer line: the integrand
    // has a kink there (|distance to the inner edge|) if it is on the edge.
    const glm::dvec3 w = outer.start - inner.start;
    const double b = glm::dot(outer.dir, inner.dir);
    const double denom = 1.0 - b * b;
    if (denom > 0.0) {
      const double u = (glm::dot(w, inner.dir) - b * glm::dot(w, outer.dir)) / denom;
      if (u > 0.0 && u < inner.length) singular_[singular_count_++] = inner.start + u * inner.dir;
    }
  }

  double Integrate() { return Piece(0.0, outer_.length, 0); }

 private:
  static constexpr int kMaxDepth = 24;

  double Inner(const glm::dvec3& x) const {
    const glm::dvec3 w = x - inner_.start;
    const double a = glm::dot(w, inner_.dir);
    const double h = glm::length(glm::cross(w, inner_.dir));
    return G(inner_.length - a, h) - G(-a, h);
  }

  double Piece(double lo, double hi, int depth) {
    const double len = hi - lo;
    const glm::dvec3 a = outer_.start + lo * outer_.dir, b = outer_.start + hi * outer_.dir;
    double d = HUGE_VAL;
    int nearest = 0;
    for (int k = 0; k < singular_count_; ++k) {
      const double dk = DistanceToSegment(singular_[k], a, b);
      if (dk < d) d = dk, nearest = k;
    }
    if (d < 0.5 * len && depth < kMaxDepth) {
      // At the nearest point's foot if it is well inside, else halve.
      double split = glm::dot(singular_[nearest] - outer_.start, outer_.dir);
      if (!(split > lo + 0.125 * len && split < hi - 0.125 * len)) split = lo + 0.5 * len;
      return Piece(lo, split, depth + 1) + Piece(split, hi, depth + 1);
    }
    // By the piece's distance from the nearest singular point over its
    // length (bench/quadrature_accuracy's skew pairs against this rule
    // graded 8x finer at order 12: worst 3.1e-6 of F, p99 3.4e-7; with
    // order 2 beyond 4 lengths and 3 beyond 2, as the area rules, 5.3e-4).
    const double rho = d / len;
    const int order = rho >= 4.0 ? 3 : rho >= 2.0 ? 4 : rho >= 1.0 ? 5 : 6;
    const GaussRule& rule = Gauss(order);
    double sum = 0.0;
    for (int i = 0; i < order; ++i) sum += rule.w[i] * Inner(outer_.start + (lo + len * rule.t[i]) * outer_.dir);
    *evaluations_ += 2 * order;  // two G()s a point
    return sum * len;
  }

  const Edge& outer_;
  const Edge& inner_;
  int* evaluations_;
  std::array<glm::dvec3, 3> singular_;
  int singular_count_ = 0;
};

// (t_i . t_j) times the double integral of ln |x - y| over the two edges;
// *skew: whether the 1D rule took it (else closed form or 0).
double EdgePairTerm(const Edge& e, const Edge& f, int* evaluations, bool* skew) {
  *skew = false;
  const double c = glm::dot(e.dir, f.dir);
  if (c == 0.0) return 0.0;
  const double sine = glm::length(glm::cross(e.dir, f.dir));
  if (sine < 1e-6) {
    // Parallel: f.dir = s e.dir. The offset along the lines is
    // z = z0 + x - s y over x in [0, L_e], y in [0, L_f].
    const double s = c > 0.0 ? 1.0 : -1.0;
    const glm::dvec3 w = e.start - f.start;
    const double z0 = glm::dot(w, e.dir);
    const double h = glm::length(glm::cross(w, e.dir));
    *evaluations += 4;  // four H()s
    const double sum = H(z0 + e.length, h) - H(z0 + e.length - s * f.length, h) - H(z0, h) + H(z0 - s * f.length, h);
    return std::abs(c) * sum;
  }
  // Outer: the shorter edge, so that the inner closed form takes the longer.
  *skew = true;
  const bool e_outer = e.length <= f.length;
  SkewPair pair(e_outer ? e : f, e_outer ? f : e, evaluations);
  return c * pair.Integrate();
}

}  // namespace

ContourFormFactorResult ContourFormFactor(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter) {
  ContourFormFactorResult result;
  if (receiver.size() < 3 || emitter.size() < 3) return result;
  const double area = geometry::Area(receiver);
  if (!(area > 0.0)) return result;
  // A frame about the receiver at the pair's scale, so that ln |x - y| is
  // of order 1 (its constant part cancels over a closed contour).
  const glm::dvec3 origin(geometry::Centroid(receiver));
  double scale = 0.0;
  for (const glm::vec3& p : receiver) scale = std::max(scale, glm::length(glm::dvec3(p) - origin));
  for (const glm::vec3& p : emitter) scale = std::max(scale, glm::length(glm::dvec3(p) - origin));
  if (!(scale > 0.0)) return result;
  std::array<Edge, 8> re{}, ee{};
  const int nr = EdgesOf(receiver, origin, scale, re), ne = EdgesOf(emitter, origin, scale, ee);
  double sum = 0.0, magnitude = 0.0, skew_magnitude = 0.0;
  for (int i = 0; i < nr; ++i)
    for (int j = 0; j < ne; ++j) {
      bool skew = false;
      const double term =
          EdgePairTerm(re[static_cast<size_t>(i)], ee[static_cast<size_t>(j)], &result.evaluations, &skew);
      sum += term;
      magnitude += std::abs(term);
      if (skew) skew_magnitude += std::abs(term);
    }
  const double to_f = scale * scale * (0.5 * std::numbers::inv_pi) / area;
  const double f = sum * to_f;
  if (!std::isfinite(f)) return result;
  result.value = std::clamp(f, 0.0, 1.0);
  // Rounding in the cancelling sum, and the 1D rule's error on skew pairs
  // (see SkewPair::Piece) taken as 1e-5 of the larger of F and their terms.
  result.error = 64.0 * std::numeric_limits<double>::epsilon() * magnitude * to_f;
  if (skew_magnitude > 0.0) result.error += 1e-5 * std::max(result.value, skew_magnitude * to_f);
  return result;
}

}  // namespace hrad::transport
