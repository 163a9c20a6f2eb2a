// Hemisphere coverage: for a surface element, the cosine-weighted fraction
// T of its front hemisphere that sees the front of some polygon. Exact
// transport gathers a coefficient sum of exactly T at every point (the form
// factors to everything it sees sum to what it sees), so T is what a
// receiver's coefficient sum is normalised to (doc/solver.md, "Row
// normalisation"). A closed enclosure has T = 1 everywhere; a ray that
// escapes, or lands on the back of a one-sided polygon (which shows no
// radiosity), counts as not covered.
//
// Estimated by rays: `first_rays` cosine-distributed directions
// (stratified), each from a uniformly drawn point of the element. Where
// every one lands on a front, T is 1 (most of an interior). Elsewhere
// `more_rays` more are cast and T is the fraction of all of them, so the
// rays go where the answer is uncertain. The rays of an element are seeded
// by its place (Hierarchy::PlaceKey): the same element gets the same T
// whatever its id, batch or thread.
#pragma once

#include <cstdint>
#include <span>

#include "hierarchy/hierarchy.h"
#include "util/parallel.h"
#include "visibility/visibility.h"

namespace hrad {

struct CoverageOptions {
  uint32_t first_rays = 16;  // a square: 4 x 4 strata
  uint32_t more_rays = 48;
};

// T for each of `elements` into `coverage` (same order); returns the rays cast.
// REQUIRES: coverage.size() == elements.size(); not called from inside a
// ParallelFor on `pool`.
uint64_t EstimateCoverage(const Hierarchy& hierarchy, const Visibility& visibility,
                          std::span<const uint32_t> elements, std::span<float> coverage, ThreadPool& pool,
                          const CoverageOptions& options = {});

}  // namespace hrad
