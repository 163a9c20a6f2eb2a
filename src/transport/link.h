// A link: light transport between two nodes, in both directions, stored at
// the solver (20 bytes: two ids, the unoccluded transfer coefficient, the
// visibility estimate, and how much the coefficient varies over its ends).
//
// One link serves both directions so that transport is reciprocal by
// construction: with effective areas A' (a surface's area, a quarter of a
// cluster's, see transfer.h), A'_a K_ab = A'_b K_ba. Links refined one
// direction at a time break that, and a closed scene then gains or loses
// energy at every bounce, amplified by 1 / (1 - rho) where reflectance is
// high. Fully occluded links are stored too: dropping them while refining
// the others would bias the solution towards shadow.
#pragma once

#include <cstdint>

#include "hierarchy/hierarchy.h"

namespace hrad {

struct Link {
  NodeId a;
  NodeId b;
  // Irradiance gathered at `a` per unit radiosity of `b`, without visibility:
  //  - surface `a`: the area-averaged form factor F_ab;
  //  - cluster `a`: the irradiance on a surface facing `b`, pushed down to
  //    each contained surface with that surface's own cosine (Sillion 1995).
  // The other direction is unoccluded * A'_a / A'_b.
  float unoccluded;
  float visibility;  // unoccluded fraction of the sample segments, in [0, 1]
  // Spread (max - min) of the point coefficient over the ends, relative to
  // the coefficient's direction of largest error (see Transfer::variation).
  float variation;
};
static_assert(sizeof(Link) == 20, "links are the solver's bulk: keep them small");

}  // namespace hrad
