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

}  // namespace

bool SolidAngleSampler::Setup(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, Triangle* t) const {
  const glm::dvec3 r0 = p0 - x_, r1 = p1 - x_, r2 = p2 - x_;
  const double l0 = glm::length(r0), l1 = glm::length(r1), l2 = glm::length(r2);
  if (!(l0 > 0.0 && l1 > 0.0 && l2 > 0.0)) return false;
  t->a = r0 / l0, t->b = r1 / l1, t->c = r2 / l2;
  const double ab = glm::dot(t->a, t->b), bc = glm::dot(t->b, t->c), ca = glm::dot(t->c, t->a);
  const double triple = std::abs(glm::dot(t->a, glm::cross(t->b, t->c)));
  // The solid angle (Van Oosterom and Strackee 1983), and the angle at a
  // between the great circles through (a, b) and (a, c) by its sine and
  // cosine: (a x b) . (a x c) = b . c - (a . b)(a . c), |(a x b) x (a x c)|
  // = |a . (b x c)|.
  t->area = 2.0 * AngleFromSinCos(triple, 1.0 + ab + bc + ca);
  const double sides = std::sqrt(std::max(0.0, 1.0 - ab * ab) * std::max(0.0, 1.0 - ca * ca));
  if (!(t->area > 0.0 && sides > 0.0)) return false;
  t->cos_alpha = (bc - ab * ca) / sides, t->sin_alpha = triple / sides;
  t->cos_ab = ab;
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
  // Its corner c' on the arc from a to c, where the angle at b makes that
  // area (Arvo's steps 2-7; sin and cos of sub - alpha by the sum rule).
  const double sin_sub = std::sin(sub), cos_sub = std::cos(sub);
  const double s = sin_sub * t->cos_alpha - cos_sub * t->sin_alpha, c = cos_sub * t->cos_alpha + sin_sub * t->sin_alpha;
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
