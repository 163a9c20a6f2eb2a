#include "scene/scene_sink.h"

namespace hrad {

namespace {
bool SameMaterial(const Material& a, const Material& b) {
  return a.name == b.name && a.reflectance == b.reflectance && a.emission == b.emission;
}
}  // namespace

Status SceneCollector::AddChunk(const std::string& /*name*/, const Scene& chunk) {
  // Map chunk materials to existing equal ones (chunks repeat a small palette).
  std::vector<uint32_t> remap(chunk.materials.size());
  for (size_t i = 0; i < chunk.materials.size(); ++i) {
    uint32_t found = static_cast<uint32_t>(scene_.materials.size());
    for (size_t j = 0; j < scene_.materials.size(); ++j)
      if (SameMaterial(scene_.materials[j], chunk.materials[i])) {
        found = static_cast<uint32_t>(j);
        break;
      }
    if (found == scene_.materials.size()) scene_.materials.push_back(chunk.materials[i]);
    remap[i] = found;
  }
  const auto vbase = static_cast<uint32_t>(scene_.positions.size());
  scene_.positions.insert(scene_.positions.end(), chunk.positions.begin(), chunk.positions.end());
  for (size_t p = 0; p < chunk.polygons.size(); ++p) {
    const auto& q = chunk.polygons[p];
    scene_.polygons.push_back({q[0] + vbase, q[1] + vbase, q[2] + vbase, q[3] + vbase});
    scene_.polygon_material.push_back(remap[chunk.polygon_material[p]]);
  }
  scene_.cameras.insert(scene_.cameras.end(), chunk.cameras.begin(), chunk.cameras.end());
  return Status::Ok();
}

}  // namespace hrad
