#include "render/lit_shader.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace hrad {
namespace {

// Barycentric weights of x in triangle (a, b, c), clamped to it, and how far
// outside it x was (0 inside).
struct Weights {
  double l1, l2, l3, outside;
};

Weights Barycentric(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, glm::dvec3 p) {
  const glm::dvec3 n = glm::cross(b - a, c - a);
  const double n2 = glm::dot(n, n);
  if (!(n2 > 0.0)) return {1.0, 0.0, 0.0, 0.0};
  const double la = glm::dot(glm::cross(c - b, p - b), n) / n2, lb = glm::dot(glm::cross(a - c, p - c), n) / n2;
  const double lc = 1.0 - la - lb;
  const double outside = std::max({0.0, -la, -lb, -lc});
  const double l1 = std::clamp(la, 0.0, 1.0), l2 = std::clamp(lb, 0.0, 1.0 - l1);
  return {l1, l2, 1.0 - l1 - l2, outside};
}

}  // namespace

glm::vec3 InterpolateVertexRadiosity(const Scene& scene, std::span<const glm::vec3> radiosity, uint32_t poly,
                                     glm::vec3 x) {
  const PolygonIndices& i = scene.polygons[poly];
  const glm::dvec3 p(x);
  auto at = [&](uint32_t a, uint32_t b, uint32_t c, const Weights& w) {
    return glm::vec3(w.l1 * glm::dvec3(radiosity[a]) + w.l2 * glm::dvec3(radiosity[b]) +
                     w.l3 * glm::dvec3(radiosity[c]));
  };
  const glm::dvec3 v0(scene.positions[i[0]]), v1(scene.positions[i[1]]), v2(scene.positions[i[2]]);
  const Weights first = Barycentric(v0, v1, v2, p);
  if (!scene.IsQuad(poly)) return at(i[0], i[1], i[2], first);
  const Weights second = Barycentric(v0, v2, glm::dvec3(scene.positions[i[3]]), p);
  return second.outside < first.outside ? at(i[0], i[2], i[3], second) : at(i[0], i[1], i[2], first);
}

Shader LitShader(const Scene& scene, std::span<const glm::vec3> radiosity, glm::vec3 eye) {
  return [&scene, radiosity, eye](const Hit& hit, glm::vec3 view_dir) {
    // Lambertian: the radiance seen is B / pi.
    return InterpolateVertexRadiosity(scene, radiosity, hit.polygon, eye + hit.t * view_dir) /
           static_cast<float>(M_PI);
  };
}

}  // namespace hrad
