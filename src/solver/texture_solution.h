// The shooting solver's result as a Solution: every polygon's radiosity
// texture, its leaves as the patches (the finest subdivision the polygon
// ever had, whether or not its elements still exist). Polygons inside a
// simplified cluster (polygon_cluster[p] != kNoChild, an index into
// `clusters`) are one patch each with that cluster's radiosity.
#pragma once

#include <memory>
#include <vector>

#include "hierarchy/hierarchy.h"
#include "hierarchy/radiosity_texture.h"
#include "hrad/solver.h"

namespace hrad {

std::unique_ptr<Solution> MakeTextureSolution(Hierarchy hierarchy, RadiosityTextures textures,
                                              std::vector<SimplifiedCluster> clusters = {},
                                              std::vector<uint32_t> polygon_cluster = {});

}  // namespace hrad
