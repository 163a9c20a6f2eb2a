// Shading a lit scene (one written by hrad solve -o) by its own vertex
// radiosity: the radiance B / pi, B interpolated across each polygon from
// its vertices' _RADIOSITY, so a picture shows the solution smoothly, not
// one flat block an element (issue 16). The same interpolation scores a lit
// scene against a reference (hrad compare), so what is seen is what is
// measured.
#pragma once

#include <cstdint>
#include <span>

#include <glm/vec3.hpp>

#include "hrad/scene.h"
#include "render/raycast.h"

namespace hrad {

// B at point x of polygon `poly`: barycentric in a triangle; a quad is
// taken as its two triangles (0, 1, 2) and (0, 2, 3), the one nearer x. The
// weights are clamped to the polygon, so a point just off it (a hit's
// rounding) gets the nearest edge's value.
// REQUIRES: radiosity.size() == scene.positions.size().
glm::vec3 InterpolateVertexRadiosity(const Scene& scene, std::span<const glm::vec3> radiosity, uint32_t poly,
                                     glm::vec3 x);

// The shader of a lit scene seen from `eye`: B / pi interpolated at each
// hit. `scene` and `radiosity` must outlive the shader.
Shader LitShader(const Scene& scene, std::span<const glm::vec3> radiosity, glm::vec3 eye);

}  // namespace hrad
