// The largest channel of an RGB value: the scalar that thresholds, bounds
// and exposures of radiosity compare (one definition for the solvers, the
// reference and the writer).
#pragma once

#include <algorithm>

#include <glm/vec3.hpp>

namespace hrad {

inline float MaxChannel(glm::vec3 v) { return std::max(v.x, std::max(v.y, v.z)); }

}  // namespace hrad
