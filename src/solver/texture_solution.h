// The shooting solver's result as a Solution: every polygon's radiosity
// texture, its leaves as the patches (the finest subdivision the polygon
// ever had, whether or not its elements still exist).
#pragma once

#include <memory>

#include "hierarchy/hierarchy.h"
#include "hierarchy/radiosity_texture.h"
#include "hrad/solver.h"

namespace hrad {

std::unique_ptr<Solution> MakeTextureSolution(Hierarchy hierarchy, RadiosityTextures textures);

}  // namespace hrad
