// ClearShaft: a proof that nothing stands between two surface elements, so
// that the links below a link between them need no visibility rays.
//
// The shaft of elements A and B is the convex hull of their corners. Every
// segment between a point of A and a point of B lies in it, so if no input
// polygon but A's and B's own enters the hull, every such segment is
// unblocked: the visibility of A and B, and of every pair of their
// sub-elements, is exactly 1, what the rays would find. (The rays of
// TransferEvaluator::Visibility run between points of the two elements
// lifted off them by the visibility offset, towards each other's side;
// they stay in the hull but for that offset.)
//
// A polygon is out of the shaft when the hull lies on one side of its plane
// (touching allowed, to `tolerance`: a wall beside a floor element, the
// element's own neighbours in its plane), or when the polygon lies wholly
// beyond one face plane of the hull or on it (to `tolerance`: a lamp's
// housing rising from the lamp's edge). Anything
// else counts as in the shaft: the test is conservative (a polygon beside
// the hull that only an edge-edge axis would separate is taken as
// blocking, and the rays are cast as before). The polygons are found by
// walking the hierarchy's clusters, a cluster skipped when its bounding box
// lies beyond a face plane of the hull or outside the hull's own box.
//
// Cost: a walk of the clusters near the shaft, stopped at the first polygon
// in it; the standard solver calls it once a link whose rays were all
// unblocked is split, and the links below inherit the answer
// (HrcSolver::Refine).
#pragma once

#include <cstdint>

#include "hierarchy/hierarchy.h"

namespace hrad {

// Whether no input polygon but those of elements `a` and `b` enters their
// shaft. REQUIRES: a and b are elements of different polygons, and the
// hierarchy's clusters are built (not released). Thread-safe (reads only).
// `tolerance`: metres, the touching allowance (a tenth of the visibility
// offset). `across`: what to answer where one element lies across the
// other's plane. The solver's links answer no (their visibility samples
// may then lie behind that plane and their rays meet the other's own
// polygon); the output's direct light, whose points behind the emitter's
// plane take no light whatever the rays say, answers as for any shaft.
enum class Across { kRefuse, kProve };
bool ShaftIsClear(const Hierarchy& hierarchy, uint32_t a, uint32_t b, float tolerance, Across across = Across::kRefuse);

}  // namespace hrad
