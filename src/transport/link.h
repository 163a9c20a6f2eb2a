// A link: light transport from an emitter node to a receiver node, stored
// at the solver (20 bytes: two ids, the unoccluded transfer coefficient, the
// visibility estimate, and how much the coefficient varies over the
// receiver). Fully occluded links are stored too: dropping them while
// refining the others would bias the solution towards shadow.
#pragma once

#include <cstdint>

#include "hierarchy/hierarchy.h"

namespace hrad {

struct Link {
  NodeId receiver;
  NodeId emitter;
  // Irradiance gathered per unit emitter radiosity, without visibility:
  //  - surface receiver: the area-averaged form factor F_{R->E} times V,
  //    so the receiver's irradiance gains transfer() * B_E;
  //  - cluster receiver: the irradiance on a surface facing the emitter,
  //    per unit B_E; pushed down to each contained surface with that
  //    surface's own cosine to the emitter (Sillion 1995).
  float unoccluded;
  float visibility;  // unoccluded fraction of the sample segments, in [0, 1]
  // Spread (max - min) of the point coefficient over the receiver: the error
  // made by giving every descendant of the receiver the same coefficient.
  float variation;

  // Irradiance at the receiver per unit emitter radiosity.
  float transfer() const { return unoccluded * visibility; }
};
static_assert(sizeof(Link) == 20, "links are the solver's bulk: keep them small");

}  // namespace hrad
