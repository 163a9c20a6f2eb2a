#include "transport/solid_angle_sampling.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "util/check.h"

namespace hrad::transport {

namespace {

// The component of v orthogonal to the unit vector a, normalised (zero if
// v is parallel to a).
glm::dvec3 OrthogonalTo(const glm::dvec3& v, const glm::dvec3& a) {
  const glm::dvec3 o = v - glm::dot(v, a) * a;
  const double len = glm::length(o);
  return len > 0.0 ? o / len : glm::dvec3(0.0);
}

// The angle between two unit vectors, accurate near 0 and pi (atan2 of
// the sine and cosine, not acos).
double AngleBetween(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// A direction in the spherical triangle of the unit vectors (a, b, c),
// uniform in solid angle (Arvo 1995): u1 picks the sub-triangle (a, b, c')
// of area u1 x the whole, u2 the point along the arc from b to c'. Returns
// false where the triangle is degenerate.
bool SampleSphericalTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, double u1, double u2,
                             glm::dvec3* w) {
  // The great circles' normals, and the triangle's angles at its corners.
  glm::dvec3 n_ab = glm::cross(a, b), n_bc = glm::cross(b, c), n_ca = glm::cross(c, a);
  const double l_ab = glm::length(n_ab), l_bc = glm::length(n_bc), l_ca = glm::length(n_ca);
  if (!(l_ab > 0.0 && l_bc > 0.0 && l_ca > 0.0)) return false;
  n_ab /= l_ab, n_bc /= l_bc, n_ca /= l_ca;
  const double alpha = AngleBetween(n_ab, -n_ca);
  const double beta = AngleBetween(n_bc, -n_ab);
  const double gamma = AngleBetween(n_ca, -n_bc);
  const double area = alpha + beta + gamma - M_PI;
  if (!(area > 0.0)) return false;
  // The sub-triangle (a, b, c') of area u1 x area: its corner c' on the
  // arc from a to c, where the angle at b makes that area.
  const double sub = u1 * area;
  const double s = std::sin(sub - alpha), t = std::cos(sub - alpha);
  const double cos_alpha = std::cos(alpha), sin_alpha = std::sin(alpha);
  const double u = t - cos_alpha;
  const double v = s + sin_alpha * glm::dot(a, b);
  const double denominator = (v * s + u * t) * sin_alpha;
  if (!(std::abs(denominator) > 0.0)) return false;
  const double q = std::clamp(((v * t - u * s) * cos_alpha - v) / denominator, -1.0, 1.0);
  const glm::dvec3 c_sub = q * a + std::sqrt(std::max(0.0, 1.0 - q * q)) * OrthogonalTo(c, a);
  // Along the arc from b to c', uniformly in the cosine of the angle from b.
  const double z = std::clamp(1.0 - u2 * (1.0 - glm::dot(c_sub, b)), -1.0, 1.0);
  *w = z * b + std::sqrt(std::max(0.0, 1.0 - z * z)) * OrthogonalTo(c_sub, b);
  const double len = glm::length(*w);
  if (!(len > 0.0)) return false;
  *w /= len;
  return true;
}

}  // namespace

double TriangleSolidAngle(const glm::dvec3& x, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  const glm::dvec3 ra = a - x, rb = b - x, rc = c - x;
  const double la = glm::length(ra), lb = glm::length(rb), lc = glm::length(rc);
  const double numerator = std::abs(glm::dot(ra, glm::cross(rb, rc)));
  const double denominator = la * lb * lc + glm::dot(ra, rb) * lc + glm::dot(rb, rc) * la + glm::dot(rc, ra) * lb;
  // atan2 keeps the half angle in [0, pi] where the denominator is negative.
  return 2.0 * std::atan2(numerator, denominator);
}

SolidAngleSample SampleBySolidAngle(const glm::dvec3& x, std::span<const glm::vec3> polygon, double u1, double u2) {
  HRAD_CHECK(polygon.size() == 3 || polygon.size() == 4);
  const glm::dvec3 p0(polygon[0]), p1(polygon[1]), p2(polygon[2]);
  const glm::dvec3 p3(polygon[polygon.size() - 1]);
  const double first = TriangleSolidAngle(x, p0, p1, p2);
  const double second = polygon.size() == 4 ? TriangleSolidAngle(x, p0, p2, p3) : 0.0;
  SolidAngleSample out;
  const double whole = first + second;
  if (!(whole >= kLeastSampledSolidAngle)) return out;
  glm::dvec3 a = p0, b = p1, c = p2;
  if (u1 * whole >= first) {
    u1 = std::min((u1 * whole - first) / second, 1.0);
    b = p2, c = p3;
  } else {
    u1 = u1 * whole / first;
  }
  glm::dvec3 w;
  if (!SampleSphericalTriangle(glm::normalize(a - x), glm::normalize(b - x), glm::normalize(c - x), u1, u2, &w))
    return out;
  // Where the direction meets the triangle's plane.
  const glm::dvec3 n = glm::cross(b - a, c - a);
  const double along = glm::dot(n, w);
  if (!(std::abs(along) > 0.0)) return out;
  const double t = glm::dot(n, a - x) / along;
  if (!(t > 0.0)) return out;
  out.point = x + t * w;
  out.direction = w;
  out.solid_angle = whole;
  return out;
}

}  // namespace hrad::transport
