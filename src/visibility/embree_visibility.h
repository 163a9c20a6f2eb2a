// Embree-level access to a Visibility, for benchmarks and tests that compare
// hrad's queries with raw Embree calls on the same BVH. Not for library code.
#pragma once

#include <cstdint>

#include <embree3/rtcore.h>

#include "visibility/visibility.h"

namespace hrad {

// The committed RTCScene behind `v`, valid as long as `v`.
// REQUIRES: v was made by Visibility::Build.
RTCScene EmbreeSceneForTesting(const Visibility& v);

// What TestSegments does with one segment before Embree: returns true and
// fills *ray (tnear/tfar in units of to - from, offsets applied) when the
// segment must be traced; otherwise returns false and sets *visible (1 for a
// segment no longer than `offset`, 0 for a non-finite one).
bool MakeOcclusionRay(const Segment& s, float offset, RTCRay* ray, uint8_t* visible);

}  // namespace hrad
