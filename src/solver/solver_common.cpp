#include "solver/solver_common.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "geometry/polygon.h"

namespace hrad {

void ShotDelivery::Begin(const glm::dvec3& sent) {
  for (int c = 0; c < 3; ++c) {
    scale[c] = 1.f;
    if (!(ratio[c] > 0.0 && sent[c] > 0.0)) continue;
    // Deliver what is sent less what is owed, as the last shot's ratio
    // predicts this one's.
    const double s = (sent[c] - owed[c]) / (ratio[c] * sent[c]);
    scale[c] = static_cast<float>(std::clamp(s, static_cast<double>(kLeastScale), 1.0));
    least = std::min(least, scale[c]);
  }
}

void ShotDelivery::End(const glm::dvec3& sent, const glm::dvec3& delivered) {
  for (int c = 0; c < 3; ++c) {
    owed[c] = owed[c] + static_cast<double>(scale[c]) * delivered[c] - sent[c];
    ratio[c] = sent[c] > 0.0 ? delivered[c] / sent[c] : 0.0;
  }
}

double RemainingChange(RunProgress& run, double change) {
  const double ratio = run.previous > 0.0 ? change / run.previous : HUGE_VAL;
  const double r = std::max(ratio, run.previous_ratio);
  run.previous = change;
  run.previous_ratio = ratio;
  run.rising = ratio >= 1.0 && ratio < HUGE_VAL ? run.rising + 1 : 0;
  if (!(r < 1.0)) return HUGE_VAL;
  return change * r / (1.0 - r);
}

namespace {

// A scene's emitted power and largest reflectance per channel, and its area.
struct PowerBudget {
  glm::dvec3 emitted{0.0}, rho_max{0.0};
  double area = 0.0;
};

PowerBudget MeasurePowerBudget(const Scene& scene) {
  PowerBudget b;
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    const std::array<glm::vec3, 4> c = scene.Corners(p);
    const double a = geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(scene.VertexCount(p))));
    const Material& m = scene.MaterialOf(p);
    b.emitted += a * glm::dvec3(m.emission);
    b.rho_max = glm::max(b.rho_max, glm::dvec3(m.reflectance));
    b.area += a;
  }
  return b;
}

}  // namespace

glm::dvec3 BoundMeanRadiosity(const Scene& scene) {
  const PowerBudget b = MeasurePowerBudget(scene);
  glm::dvec3 mean(0.0);
  for (int c = 0; c < 3; ++c)
    if (b.rho_max[c] < 1.0 && b.area > 0.0) mean[c] = b.emitted[c] / ((1.0 - b.rho_max[c]) * b.area);
  return mean;
}

double EnergyBoundPower(const Scene& scene) {
  const PowerBudget b = MeasurePowerBudget(scene);
  double bound = 0.0;
  for (int c = 0; c < 3; ++c) {
    if (!(b.emitted[c] > 0.0)) continue;
    if (!(b.rho_max[c] < 1.0)) return HUGE_VAL;
    bound = std::max(bound, b.emitted[c] / (1.0 - b.rho_max[c]));
  }
  return bound;
}

EnergyFigures MeasureEnergy(const Scene& scene, const Solution& solution) {
  glm::dvec3 emitted(0.0), rho_max(0.0), held(0.0), absorbed(0.0);
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    const Material& m = scene.MaterialOf(p);
    rho_max = glm::max(rho_max, glm::dvec3(m.reflectance));
  }
  solution.ForEachLeaf([&](const LeafPatch& leaf) {
    const double a = static_cast<double>(leaf.area);
    const Material& m = scene.MaterialOf(leaf.polygon);
    emitted += a * glm::dvec3(m.emission);
    held += a * glm::dvec3(leaf.radiosity);
    absorbed += a * (glm::dvec3(1.0) - glm::dvec3(m.reflectance)) * glm::dvec3(leaf.irradiance);
  });
  EnergyFigures f;
  for (int c = 0; c < 3; ++c)
    if (emitted[c] > 0.0 && rho_max[c] < 1.0)
      f.bound_excess = std::max(f.bound_excess, held[c] * (1.0 - rho_max[c]) / emitted[c] - 1.0);
  const double emitted_sum = emitted.x + emitted.y + emitted.z;
  if (emitted_sum > 0.0) f.absorbed_fraction = (absorbed.x + absorbed.y + absorbed.z) / emitted_sum;
  return f;
}

IterationReport MakeIterationReport(const RunProgress& run, uint64_t links, uint64_t rays,
                                    const Checkpointer* checkpointer) {
  IterationReport r;
  r.iteration = run.iterations;
  r.links = links;
  r.rays = rays;
  r.residual = run.residual;
  r.elapsed_s = run.elapsed_s;
  if (checkpointer) {
    r.store_bytes = checkpointer->store_bytes();
    checkpointer->ReportIo(r);
  }
  return r;
}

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

ElementFloor::ElementFloor(const SolverOptions& options, float visibility_offset) {
  const double offset = static_cast<double>(visibility_offset);
  min_area_ = options.min_element_area > 0.0 ? options.min_element_area : offset * offset;
  if (options.max_subdivision_depth > 0) depth_factor_ = std::pow(0.25, options.max_subdivision_depth);
}

}  // namespace hrad
