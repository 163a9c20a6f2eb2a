#include "solver/solve_identity.h"

#include "util/hash64.h"

namespace hrad {

namespace {
void AddVec(Hash64& h, glm::vec3 v) {
  h.AddFloat(v.x);
  h.AddFloat(v.y);
  h.AddFloat(v.z);
}
}  // namespace

uint64_t SceneFingerprint(const Scene& scene) {
  Hash64 h;
  h.AddValue(uint64_t{scene.positions.size()});
  for (glm::vec3 p : scene.positions) AddVec(h, p);
  h.AddValue(uint64_t{scene.polygons.size()});
  h.Add({reinterpret_cast<const uint8_t*>(scene.polygons.data()), scene.polygons.size() * sizeof(PolygonIndices)});
  h.Add({reinterpret_cast<const uint8_t*>(scene.polygon_material.data()),
         scene.polygon_material.size() * sizeof(uint32_t)});
  h.AddValue(uint64_t{scene.materials.size()});
  for (const Material& m : scene.materials) {
    AddVec(h, m.reflectance);
    AddVec(h, m.emission);
  }
  return h.value();
}

uint64_t OptionsFingerprint(const SolverOptions& o) {
  Hash64 h;
  h.AddValue(static_cast<uint32_t>(o.algorithm));
  h.AddDouble(o.epsilon);
  h.AddValue(static_cast<uint8_t>(o.local_epsilon));
  h.AddDouble(o.variation_tolerance);
  h.AddDouble(o.epsilon_floor);
  // Only where it is not plain BFA: stores of runs made before it keep their fingerprint.
  if (o.partial_visibility_weight != 1.0) h.AddDouble(o.partial_visibility_weight);
  h.AddDouble(o.min_element_area);
  h.AddValue(static_cast<int32_t>(o.max_subdivision_depth));
  h.AddValue(static_cast<int32_t>(o.visibility_samples));
  h.AddValue(static_cast<uint8_t>(o.leaf_correction));
  if (o.level_sums) h.AddValue(uint8_t{0x4C});  // only when on: stores of earlier runs keep their fingerprint
  if (!o.conserve_delivery) h.AddValue(uint8_t{0x44});  // only when off, as level_sums
  h.AddValue(static_cast<uint32_t>(o.gather));
  h.AddValue(o.memory_budget_bytes);
  h.AddValue(static_cast<uint8_t>(o.page_textures));  // counting paged textures changes the budget's decisions
  h.AddValue(static_cast<uint8_t>(o.texture_replacement));
  h.AddValue(static_cast<uint8_t>(o.simplify_view.has_value()));
  if (o.simplify_view) {
    AddVec(h, o.simplify_view->eye);
    AddVec(h, o.simplify_view->target);
    AddVec(h, o.simplify_view->up);
    h.AddFloat(o.simplify_view->yfov);
    h.AddFloat(o.simplify_view->aspect);
  }
  h.AddValue(static_cast<int32_t>(o.simplify_height));
  h.AddDouble(o.simplify_pixels);
  h.AddDouble(o.tolerance);
  h.AddValue(static_cast<int32_t>(o.max_iterations));
  h.AddValue(o.seed);
  return h.value();
}

}  // namespace hrad
