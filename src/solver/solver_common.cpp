#include "solver/solver_common.h"

#include <glm/geometric.hpp>

#include "geometry/polygon.h"

namespace hrad {

TransferOptions MakeTransferOptions(const SolverOptions& o) {
  TransferOptions t;
  t.visibility_samples = o.visibility_samples;
  t.seed = o.seed;
  t.compute_variation = o.algorithm == Algorithm::kHrc && o.variation_tolerance > 0.0;
  return t;
}

double EmittedPower(const Scene& scene) {
  glm::dvec3 power(0.0);
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    const Material& m = scene.MaterialOf(p);
    if (!m.IsEmitter()) continue;
    const std::array<glm::vec3, 4> c = scene.Corners(p);
    power += glm::dvec3(m.emission) *
             geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(scene.VertexCount(p))));
  }
  return std::max(power.x, std::max(power.y, power.z));
}

double MinElementArea(const Hierarchy& hierarchy, const SolverOptions& options) {
  if (options.min_element_area > 0.0) return options.min_element_area;
  const ClusterNode& root = hierarchy.cluster(0);
  const double diag = glm::length(glm::dvec3(root.hi) - glm::dvec3(root.lo));
  return 1e-4 * diag * diag;
}

}  // namespace hrad
