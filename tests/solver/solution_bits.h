// The shooting solver's radiosity as bits, for tests that compare solves
// that must agree exactly (checkpoints, paging).
#pragma once

#include <cstring>
#include <vector>

#include "solver/shooting_solver.h"

namespace hrad {

inline std::vector<float> RadiosityBits(const ShootingSolver& solver) {
  std::vector<float> out;
  solver.textures().ForEachRadiosity([&](glm::vec3 b) { out.insert(out.end(), {b.x, b.y, b.z}); });
  return out;
}

inline bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace hrad
