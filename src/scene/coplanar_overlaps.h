// Coplanar overlaps: two polygons that lie in one plane, face the same way
// and overlap (a decal on a wall, a rug on a floor, geometry duplicated by
// an export). A radiosity solver lights and reflects both where they
// overlap, so the region sends its light twice (the hard case
// coplanar-overlap gained 11% of the emitted power), where a path meets one
// of them. This cuts the larger polygon of each such pair around the
// smaller one, which stays whole: the smaller is taken to lie on top (a
// decal), and of two equal ones (a duplicate) the later in the file is the
// one cut, away. Opposite-facing coincident polygons (a two-sided surface)
// are not overlaps.
//
// Covers: a polygon just in front of another that faces the same way (a
// light panel 0.1 mm under a ceiling, as in the published Cornell box; a
// rug or a picture modelled a little off the floor or the wall) hides the
// part of it that it covers in a cavity as deep as the gap, which the room
// lights only through its rim: about 4 gap / size of the light the covered
// part would get in the open. Where the gap is at most kCoverGapShare of
// the covered part's size that part is dark and never seen, and a solver
// that kept it would mesh the cover's outline across it: elements that
// straddle the outline average the dark cavity with the lit surface beside
// it, a dark rim around every such light (the Cornell box's ceiling: its
// two points of largest error against a path-traced bake, 83% of the
// squared error). So the polygon behind is cut around the cover, its
// covered part removed, as for a decal; one that emits is left whole (its
// light into the cavity is part of what it emits).
#pragma once

#include <cstddef>

#include "hrad/scene.h"

namespace hrad {

inline constexpr double kCoverGapShare = 1e-2;

struct CoplanarOverlapReport {
  size_t pairs = 0;    // overlapping pairs found (covers included)
  size_t covers = 0;   // of them, covers (a gap wider than the tolerance)
  size_t cut = 0;      // polygons cut (each replaced by its pieces, or removed when covered)
  size_t cut_by_cover = 0;  // of them, those a cover cut (alone or with overlaps)
  size_t pieces = 0;   // polygons made of what was left of them
};

// Finds the overlaps (polygons whose planes agree within `tolerance`
// metres, normals within 1e-3 rad, sharing more than 1e-3 of the smaller's
// area) and the covers (the same, with the one in front at most
// kCoverGapShare x the square root of the shared area away, and at most
// that share of the median polygon's size: the bound of the search) and
// cuts them. Each cut polygon's pieces (fans of quads and a
// triangle at most) take its place in the polygon list, with its
// material, on new vertices; the order is otherwise kept. Transient memory: 8 bytes a polygon, and a plane's
// candidates.
CoplanarOverlapReport ResolveCoplanarOverlaps(Scene& scene, double tolerance);

}  // namespace hrad
