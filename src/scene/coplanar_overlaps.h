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
#pragma once

#include <cstddef>

#include "hrad/scene.h"

namespace hrad {

struct CoplanarOverlapReport {
  size_t pairs = 0;    // overlapping pairs found
  size_t cut = 0;      // polygons cut (each replaced by its pieces, or removed when covered)
  size_t pieces = 0;   // polygons made of what was left of them
};

// Finds the overlaps (polygons whose planes agree within `tolerance`
// metres, normals within 1e-3 rad, sharing more than 1e-3 of the smaller's
// area) and cuts them. Each cut polygon's pieces (fans of quads and a
// triangle at most) take its place in the polygon list, with its
// material, on new vertices; the order is otherwise kept. Transient memory: 8 bytes a polygon, and a plane's
// candidates.
CoplanarOverlapReport ResolveCoplanarOverlaps(Scene& scene, double tolerance);

}  // namespace hrad
