// The solver's per-node state, indexed like the hierarchy's pools.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace hrad {

// Irradiance gathered by a cluster from one link: it reaches each contained
// surface scaled by that surface's cosine to `direction` (towards the emitter).
struct DirectionalIrradiance {
  glm::vec3 direction;
  glm::vec3 irradiance;  // W/m^2 on a surface facing the emitter
};

// What `dirs` give a surface of unit normal `n`, each by its cosine (none
// from behind), added to `start` in their order.
inline glm::vec3 IrradianceOn(glm::vec3 n, std::span<const DirectionalIrradiance> dirs, glm::vec3 start = glm::vec3(0.f)) {
  for (const DirectionalIrradiance& d : dirs) start += std::max(0.f, glm::dot(n, d.direction)) * d.irradiance;
  return start;
}

struct RadiosityState {
  std::vector<glm::vec3> element_radiosity;   // B, W/m^2
  // H gathered by links at this element this iteration; after push-pull a
  // leaf's entry holds its total irradiance (its own and its ancestors').
  std::vector<glm::vec3> element_irradiance;
  // Per element, the leaf kernel correction (SolverOptions::leaf_correction)
  // of the irradiance inherited from ancestor elements; 1 for inner
  // elements and where there is none.
  std::vector<float> element_correction;
  std::vector<glm::vec3> cluster_radiosity;   // area-weighted mean B of the contents
  // Irradiance gathered by clusters this iteration, grouped by cluster:
  // entries [cluster_first[c], cluster_first[c + 1]).
  std::vector<uint32_t> cluster_first;
  std::vector<DirectionalIrradiance> cluster_irradiance;

  // Per element: radiosity, irradiance and correction.
  static constexpr size_t kBytesPerElement = 2 * sizeof(glm::vec3) + sizeof(float);
  size_t element_bytes() const {
    return (element_radiosity.capacity() + element_irradiance.capacity()) * sizeof(glm::vec3) +
           element_correction.capacity() * sizeof(float);
  }
  size_t cluster_bytes() const {
    return cluster_radiosity.capacity() * sizeof(glm::vec3) + cluster_first.capacity() * sizeof(uint32_t) +
           cluster_irradiance.capacity() * sizeof(DirectionalIrradiance);
  }
};

}  // namespace hrad
