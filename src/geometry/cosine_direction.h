// Cosine-distributed directions about a surface's normal, for the
// estimates that cast rays over a point's hemisphere (the coverage of a
// receiver's hemisphere, transport/hemisphere_coverage.h; a lit-scene
// vertex's openness, output/local_openness.h): Malley's method, a uniform
// point of the unit disk lifted to the hemisphere.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace hrad::geometry {

// Two unit tangents that make an orthonormal frame with the unit normal n.
struct TangentFrame {
  glm::vec3 t, b;
};
inline TangentFrame FrameAbout(glm::vec3 n) {
  const glm::vec3 t = glm::normalize(std::abs(n.x) > 0.5f ? glm::cross(n, glm::vec3(0.f, 1.f, 0.f))
                                                          : glm::cross(n, glm::vec3(1.f, 0.f, 0.f)));
  return {t, glm::cross(n, t)};
}

// The direction for (r1, r2) in [0, 1)^2: r1 the squared sine of its angle
// to n, r2 its turn about n (stratify them for stratified directions).
inline glm::vec3 CosineDirection(glm::vec3 n, const TangentFrame& f, float r1, float r2) {
  const float r = std::sqrt(r1), phi = 6.28318531f * r2;
  return r * std::cos(phi) * f.t + r * std::sin(phi) * f.b + std::sqrt(std::max(0.f, 1.f - r1)) * n;
}

}  // namespace hrad::geometry
