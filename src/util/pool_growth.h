// How the solvers' pools grow. A memory budget holds their capacities, so
// they grow by an eighth, not by doubling; and a solver that must not
// overrun the budget asks before an allocation what the next step would
// add (Hierarchy::SubdivideGrowthBytes and the like), which needs the same
// formula as the growth itself: both use this.
#pragma once

#include <cstddef>

namespace hrad {

// The capacity to reserve when `n` slots no longer fit: an eighth more,
// and at least `least_step` more.
constexpr size_t GrownCapacity(size_t n, size_t least_step = 64) { return n + n / 8 + least_step; }

}  // namespace hrad
