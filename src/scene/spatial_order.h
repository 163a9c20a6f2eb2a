// Polygon ids in spatial order.
//
// The radiosity textures page out in chunks of consecutive polygon ids
// (hierarchy/radiosity_texture.h), and the solver's traversal visits the
// polygons cluster by cluster, that is, place by place. A scene whose ids
// say nothing of where its polygons lie (exported by material or by layer,
// or shuffled) makes every chunk hold polygons from all over the scene, and
// each is read back again and again: SH with its polygons shuffled, under a
// 1 MiB texture cap, read 38x the chunks of SH in its own order, in 4.1x
// the in-core time (bench/texture_paging --shuffle).
#pragma once

#include "hrad/scene.h"

namespace hrad {

// Renumbers the polygons of `scene` (polygons and polygon_material together)
// in the order of recursive median splits of their centroids along the
// longest axis, the splits the cluster hierarchy makes (hierarchy/
// hierarchy.h), so that consecutive ids lie in one cluster subtree, the
// unit the solver's traversal visits. (A Morton order on the scene's
// bounds was tried first: on SH, against the generator's own room-by-room
// order, it read back 10x the chunks.) Positions, materials and cameras are
// not touched, so per-vertex data (a lit scene's _RADIOSITY) stays valid.
// Deterministic: the same scene gives the same order. Takes 16 bytes a
// polygon while it runs. REQUIRES: fewer than 2^31 polygons.
void OrderPolygonsSpatially(Scene& scene);

}  // namespace hrad
