// A diagnostic tool's scene: loaded from its file with its visibility
// structure built, or a message on stderr (the tool then exits 1).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <glm/geometric.hpp>

#include "hrad/scene_io.h"
#include "hrad/solver.h"
#include "visibility/visibility.h"

namespace hrad {

struct DiagnosticScene {
  Scene scene;
  std::unique_ptr<Visibility> visibility;
};

inline std::optional<DiagnosticScene> LoadDiagnosticScene(const std::string& path) {
  auto scene = LoadScene(path);
  if (!scene.ok()) {
    std::fprintf(stderr, "%s\n", scene.status().message().c_str());
    return std::nullopt;
  }
  DiagnosticScene out{std::move(*scene), nullptr};
  auto visibility = Visibility::Build(out.scene);
  if (!visibility.ok()) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), visibility.status().message().c_str());
    return std::nullopt;
  }
  out.visibility = std::move(*visibility);
  return out;
}

// A diagnostic's solver options from its command line: argv[2] "shoot" (else
// the standard solver), argv[3] a budget in MiB (0: none).
inline SolverOptions DiagnosticOptions(int argc, char** argv) {
  SolverOptions options;
  if (argc > 2 && std::strcmp(argv[2], "shoot") == 0) options.algorithm = Algorithm::kShoot;
  if (argc > 3) options.memory_budget_bytes = static_cast<uint64_t>(std::atof(argv[3]) * 1048576.0);
  return options;
}

// The point at (u, v) in [0, 1)^2 of a triangle or a quad (bilinear; a
// triangle's (u, v) folded into it): uniform by area on a triangle or a
// parallelogram.
inline glm::vec3 PointOnCorners(std::span<const glm::vec3> corners, float u, float v) {
  if (corners.size() == 4)
    return (1 - u) * (1 - v) * corners[0] + u * (1 - v) * corners[1] + u * v * corners[2] + (1 - u) * v * corners[3];
  if (u + v > 1.f) u = 1.f - u, v = 1.f - v;
  return corners[0] + u * (corners[1] - corners[0]) + v * (corners[2] - corners[0]);
}

// A polygon's normal times twice its area (the cross product of a quad's
// diagonals, or of a triangle's edges; planar polygons).
inline glm::vec3 AreaNormal(const Scene& scene, size_t p) {
  const auto c = scene.Corners(p);
  return scene.IsQuad(p) ? glm::cross(c[2] - c[0], c[3] - c[1]) : glm::cross(c[1] - c[0], c[2] - c[0]);
}

// A cosine-distributed direction about the unit normal n from (r1, r2) in [0, 1)^2.
inline glm::vec3 CosineDirection(glm::vec3 n, float r1, float r2) {
  const glm::vec3 t = std::abs(n.x) < 0.9f ? glm::normalize(glm::cross(n, glm::vec3(1, 0, 0)))
                                           : glm::normalize(glm::cross(n, glm::vec3(0, 1, 0)));
  const glm::vec3 b = glm::cross(n, t);
  const float r = std::sqrt(r1), phi = 2.f * static_cast<float>(M_PI) * r2;
  return r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.f, 1.f - r1)) * n;
}

}  // namespace hrad
