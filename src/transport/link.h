// A link: light transport between two nodes, in both directions, stored at
// the solver (20 bytes: two ids, the unoccluded transfer coefficient, the
// visibility estimate, and how much the coefficient varies over its ends or,
// with a cluster at an end, which of the cluster's samples its rays saw).
//
// One link serves both directions so that transport is reciprocal by
// construction: with effective areas A' (a surface's area, a quarter of a
// cluster's, see transfer.h), A'_a K_ab = A'_b K_ba. Links refined one
// direction at a time break that, and a closed scene then gains or loses
// energy at every bounce, amplified by 1 / (1 - rho) where reflectance is
// high. Fully occluded links are stored too: dropping them while refining
// the others would bias the solution towards shadow.
#pragma once

#include <algorithm>
#include <bit>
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
  // Surface pairs: the spread (max - min) of the point coefficient over the
  // ends, relative to the coefficient's direction of largest error (see
  // Transfer::variation), as float bits. A link with a cluster at an end
  // has no spread of its own (its variation is its coefficient) and keeps
  // here instead which samples of each cluster end exchanged its light
  // (Transfer::receiver_seen at `a` in the low byte, at `b` in the next).
  // The top bit, either way (a spread is never negative): the link was
  // split from one whose rays were partly blocked (near_shadow()).
  uint32_t detail;

  static constexpr uint32_t kNearShadowBit = 1u << 31;

  static Link Make(NodeId a, NodeId b, float unoccluded, float visibility, float variation, uint8_t seen_a,
                   uint8_t seen_b, bool near_shadow = false) {
    const bool cluster = a.is_cluster() || b.is_cluster();
    const uint32_t d = cluster ? static_cast<uint32_t>(seen_a) | static_cast<uint32_t>(seen_b) << 8
                               : std::bit_cast<uint32_t>(std::max(variation, 0.f)) & ~kNearShadowBit;
    return {a, b, unoccluded, visibility, d | (near_shadow ? kNearShadowBit : 0u)};
  }
  float variation() const {
    return a.is_cluster() || b.is_cluster() ? unoccluded * visibility
                                            : std::bit_cast<float>(detail & ~kNearShadowBit);
  }
  // Split from a link whose occlusion rays were partly blocked: a shadow's
  // edge may cross it (SolverOptions::partial_visibility_weight).
  bool near_shadow() const { return (detail & kNearShadowBit) != 0; }
  // The samples seen at the end `b_end` ? b : a (0 at a surface end).
  uint8_t seen(bool b_end) const {
    if (!(a.is_cluster() || b.is_cluster())) return 0;
    return static_cast<uint8_t>(detail >> (b_end ? 8 : 0));
  }
};
static_assert(sizeof(Link) == 20, "links are the solver's bulk: keep them small");

}  // namespace hrad
