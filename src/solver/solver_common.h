// Small pieces both solvers use the same way.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/vec3.hpp>

#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "transport/transfer.h"

namespace hrad {

inline float MaxChannel(glm::vec3 v) { return std::max(v.x, std::max(v.y, v.z)); }

// What is still to come after a change of `last` that followed one of
// `previous`, if the changes fall geometrically (each iteration the last
// reflected once more): last r / (1 - r), r = last / previous; infinite
// while they do not fall.
inline double GeometricRemainder(double last, double previous) {
  const double ratio = previous > 0.0 ? last / previous : 1.0;
  return ratio < 1.0 ? last * ratio / (1.0 - ratio) : HUGE_VAL;
}

// The transfer settings a solve's options ask for.
TransferOptions MakeTransferOptions(const SolverOptions& options);

// Largest channel of the power the scene emits (W): the scale of epsilon.
double EmittedPower(const Scene& scene);

// SolverOptions::min_element_area, or its default for this hierarchy
// (1e-4 x the bounding diagonal squared).
double MinElementArea(const Hierarchy& hierarchy, const SolverOptions& options);

}  // namespace hrad
