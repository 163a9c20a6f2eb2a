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
#include "solver/scratch_store.h"

namespace hrad {

// A budgeted solve's textures stay paged in its solution (read back a
// chunk at a time as the output walks the polygons, evicted past the same
// cap as in the solve): with every chunk read back at the end, the output
// held all textures at once (MH at --memory 16MiB: the output raised the
// process's peak 14.1 MB over the solve's, 5.1 MB with the textures paged
// and the clusters freed). `store` holds the chunks the textures list as
// stored.
struct TexturePaging {
  std::unique_ptr<ScratchStore> store;
  uint64_t cap_bytes = 0, mapped_bytes = 0;
};

// The hierarchy's clusters and subdivision are freed (the textures hold
// the leaves). With `paging.store`, reads bring chunks back from it: a
// chunk that cannot be read throws TextureBackingError out of the read.
// The solution's reads are serialised (a read may evict).
std::unique_ptr<Solution> MakeTextureSolution(Hierarchy hierarchy, RadiosityTextures textures,
                                              std::vector<SimplifiedCluster> clusters = {},
                                              std::vector<uint32_t> polygon_cluster = {},
                                              TexturePaging paging = {});

}  // namespace hrad
