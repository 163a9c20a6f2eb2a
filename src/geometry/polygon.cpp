#include "geometry/polygon.h"

#include <algorithm>
#include <cmath>

namespace hrad::geometry {

bool IsPlanarConvexQuad(std::span<const glm::vec3, 4> q, double rel_tol) {
  glm::dvec3 n = AreaVector(q);
  double len = glm::length(n);
  if (!(len > 0.0)) return false;
  n /= len;
  glm::dvec3 c(Centroid(q));
  double diameter = std::max(glm::length(glm::dvec3(q[2]) - glm::dvec3(q[0])),
                             glm::length(glm::dvec3(q[3]) - glm::dvec3(q[1])));
  // Planarity: every corner within tolerance of the mean plane.
  for (const auto& p : q)
    if (std::abs(glm::dot(glm::dvec3(p) - c, n)) > rel_tol * diameter) return false;
  // Convexity: each corner's turn has a positive component along the normal.
  for (int i = 0; i < 4; ++i) {
    glm::dvec3 a(q[i]), b(q[(i + 1) % 4]), d(q[(i + 2) % 4]);
    double turn = glm::dot(glm::cross(b - a, d - b), n);
    if (!(turn > 1e-12 * diameter * diameter)) return false;
  }
  return true;
}

}  // namespace hrad::geometry
