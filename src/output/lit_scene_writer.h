// WriteLitScene: the solved (lit) scene as glTF (doc/gltf.md, "Lit scenes").
//
// Every input polygon is written as its leaf elements (one quad or triangle
// each, with the input polygon's material, so LoadScene reads the file as the
// same scene, finer meshed). Each vertex carries
//  - _RADIOSITY (FLOAT VEC3): radiosity B in W/m^2, linear RGB, the
//    area-weighted mean of the leaves of the same input polygon that touch
//    the vertex (a corner of theirs, or a point inside one of their edges: a
//    T-junction); with a DirectLight (output/direct_light.h), plus the
//    reflectance times the vertex's own direct light less the leaves' mean
//    of it (each leaf's: the mean of its corners'), and a leaf across which
//    the direct light bends (see SplitForDirectLight) is written as up to
//    three levels of its quarters, each with the leaf's radiosity moved by
//    its share of the direct light, so that shadows and a light's falloff
//    are drawn finer than the solve's leaves (the leaf's mean is kept);
//  - COLOR_0 (FLOAT VEC3): a display colour, linear RGB in [0, 1]: radiance
//    B / pi times an exposure pi / B_white, where B_white is the largest
//    channel of any non-emitter leaf's radiosity (of any leaf when every
//    polygon emits; 1 when all are black), clamped to [0, 1].
// Vertices are shared among the leaves of one input polygon (by their
// parameter coordinates), not across polygons. Cameras are copied. The scene
// is streamed through GltfStreamWriter in chunks, so memory stays at one chunk
// (about `polygons_per_chunk` leaf polygons) plus one input polygon's leaves.
// Polygons inside a simplified cluster (SolverOptions::simplify_view) are
// written whole, with the cluster's radiosity. Output is deterministic.
#pragma once

#include <cstdint>
#include <string>

#include "hrad/scene.h"
#include "hrad/solver.h"
#include "hrad/status.h"

namespace hrad {

class DirectLight;

// REQUIRES: `solution` was solved for `scene`. Errors: a path that cannot be
// written (IoError, naming the path; no temporary file is left), a paged
// solution whose chunks cannot be read back (IoError), a leaf that
// does not fit the scene (InvalidInput).
// With `direct`, each vertex's direct light is gathered again there (see
// output/direct_light.h).
Status WriteLitScene(const Scene& scene, const Solution& solution, const std::string& path,
                     uint32_t polygons_per_chunk = 65536, const DirectLight* direct = nullptr);

// The leaf polygons a chunk of the lit scene holds under a memory budget
// (bytes; 0: none): as many as a sixteenth of the budget holds, 1,024 to
// 65,536. A chunk is memory the output holds beside the solution, about
// kLitChunkBytesPerPolygon a leaf polygon (most are one leaf with four
// vertices of their own, and the arrays grow by doubling): at 65,536 it was
// 12 MB, twice the budget of SH solved under --memory 6MiB.
inline constexpr uint64_t kLitChunkBytesPerPolygon = 180;
uint32_t LitChunkPolygons(uint64_t memory_budget_bytes);

// The simplified clusters of `solution` as the paper displays them: each
// its bounding box, six outward-facing quads with its radiosity
// (_RADIOSITY, COLOR_0 with WriteLitScene's exposure) and its mean
// reflectance (material "hrad_simplified_cluster"); cameras copied. Errors
// as WriteLitScene's.
Status WriteSimplifiedClusters(const Scene& scene, const Solution& solution, const std::string& path);

}  // namespace hrad
