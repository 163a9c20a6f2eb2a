// Pierced polygons: a polygon that passes through a wall (a shelf pushed
// through it, a floor modelled as one slab under a partition, a wall's
// panel run past the corner). A radiosity element that straddles the wall
// gathers light on the lit side and sends it from the dark side: the hard
// case `piercing` came out 7-14x too bright near the floor behind its wall,
// +23% in the mean. This cuts such a polygon along the wall's plane, so
// that no element of it lies on both sides.
//
// A polygon P is cut along the plane of Q where P crosses that plane (its
// corners lie beyond it on both sides by more than `tolerance`) and where
// the polygons lying in that plane cover at least half of the line P
// crosses it along: a barrier across P, not a box standing on it (a box's
// side covers a little of a floor's line, and what the floor sends from
// under the box reaches nothing). Pieces thinner than 1e-3 of P's area are
// not cut off.
#pragma once

#include <cstddef>

#include "hrad/scene.h"

namespace hrad {

struct PiercedPolygonReport {
  size_t pierced = 0;  // polygons cut
  size_t planes = 0;   // cutting planes applied to them, all together
  size_t pieces = 0;   // polygons made of them
};

// Finds and cuts the pierced polygons. Each cut one's pieces take its
// place in the polygon list, with its material, on new vertices
// (cutting::ReplaceByPieces). Transient memory: about 30 bytes a
// polygon (a bounding-volume hierarchy over the polygons' boxes).
PiercedPolygonReport CutPiercedPolygons(Scene& scene, double tolerance);

}  // namespace hrad
