#include "transport/solid_angle_sampling.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "util/angle.h"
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

// The angle between two unit vectors, accurate near 0 and pi.
double AngleBetween(const glm::dvec3& a, const glm::dvec3& b) {
  return AngleFromSinCos(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

}  // namespace

bool SolidAngleSampler::Setup(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, Triangle* t) const {
  const glm::dvec3 r0 = p0 - x_, r1 = p1 - x_, r2 = p2 - x_;
  const double l0 = glm::length(r0), l1 = glm::length(r1), l2 = glm::length(r2);
  if (!(l0 > 0.0 && l1 > 0.0 && l2 > 0.0)) return false;
  t->a = r0 / l0, t->b = r1 / l1, t->c = r2 / l2;
  // The great circles' normals, and the triangle's angles at its corners.
  glm::dvec3 n_ab = glm::cross(t->a, t->b), n_bc = glm::cross(t->b, t->c), n_ca = glm::cross(t->c, t->a);
  const double l_ab = glm::length(n_ab), l_bc = glm::length(n_bc), l_ca = glm::length(n_ca);
  if (!(l_ab > 0.0 && l_bc > 0.0 && l_ca > 0.0)) return false;
  n_ab /= l_ab, n_bc /= l_bc, n_ca /= l_ca;
  t->alpha = AngleBetween(n_ab, -n_ca);
  const double beta = AngleBetween(n_bc, -n_ab), gamma = AngleBetween(n_ca, -n_bc);
  t->area = t->alpha + beta + gamma - M_PI;
  if (!(t->area > 0.0)) return false;
  t->cos_alpha = std::cos(t->alpha), t->sin_alpha = std::sin(t->alpha);
  t->cos_ab = glm::dot(t->a, t->b);
  t->corner = p0;
  t->normal = glm::cross(p1 - p0, p2 - p0);
  return true;
}

SolidAngleSampler::SolidAngleSampler(const glm::dvec3& x, std::span<const glm::vec3> polygon) : x_(x) {
  HRAD_CHECK(polygon.size() == 3 || polygon.size() == 4);
  const glm::dvec3 p0(polygon[0]), p1(polygon[1]), p2(polygon[2]);
  if (Setup(p0, p1, p2, &triangles_[static_cast<size_t>(count_)])) ++count_;
  if (polygon.size() == 4 && Setup(p0, p2, glm::dvec3(polygon[3]), &triangles_[static_cast<size_t>(count_)])) ++count_;
  for (int i = 0; i < count_; ++i) whole_ += triangles_[static_cast<size_t>(i)].area;
  if (!(whole_ >= kLeastSampledSolidAngle)) whole_ = 0.0, count_ = 0;
}

bool SolidAngleSampler::Sample(double u1, double u2, SolidAngleSample* out) const {
  if (count_ == 0) return false;
  // The triangle, in proportion to its solid angle, and u1 rescaled in it.
  const Triangle* t = &triangles_[0];
  u1 *= whole_;
  if (count_ == 2 && u1 >= t->area) u1 -= t->area, t = &triangles_[1];
  const double sub = std::clamp(u1, 0.0, t->area);  // the sub-triangle (a, b, c') of this area
  // Its corner c' on the arc from a to c, where the angle at b makes that area (Arvo's steps 2-7).
  const double s = std::sin(sub - t->alpha), c = std::cos(sub - t->alpha);
  const double u = c - t->cos_alpha;
  const double v = s + t->sin_alpha * t->cos_ab;
  const double denominator = (v * s + u * c) * t->sin_alpha;
  if (!(std::abs(denominator) > 0.0)) return false;
  const double q = std::clamp(((v * c - u * s) * t->cos_alpha - v) / denominator, -1.0, 1.0);
  const glm::dvec3 c_sub = q * t->a + std::sqrt(std::max(0.0, 1.0 - q * q)) * OrthogonalTo(t->c, t->a);
  // Along the arc from b to c', uniformly in the cosine of the angle from b.
  const double z = std::clamp(1.0 - u2 * (1.0 - glm::dot(c_sub, t->b)), -1.0, 1.0);
  glm::dvec3 w = z * t->b + std::sqrt(std::max(0.0, 1.0 - z * z)) * OrthogonalTo(c_sub, t->b);
  const double len = glm::length(w);
  if (!(len > 0.0)) return false;
  w /= len;
  // Where the direction meets the triangle's plane.
  const double along = glm::dot(t->normal, w);
  if (!(std::abs(along) > 0.0)) return false;
  const double distance = glm::dot(t->normal, t->corner - x_) / along;
  if (!(distance > 0.0)) return false;
  out->point = x_ + distance * w;
  out->direction = w;
  return true;
}

}  // namespace hrad::transport
