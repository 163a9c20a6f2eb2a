// What a checkpoint must match to be resumed: the scene it solved and the
// options that shape its result, as fingerprints (util/hash64.h).
#pragma once

#include <cstdint>

#include "hrad/scene.h"
#include "hrad/solver.h"

namespace hrad {

// Geometry, materials (reflectance, emission) and their assignment; not
// names or cameras, which no solve reads.
uint64_t SceneFingerprint(const Scene& scene);
// Every option that changes the radiosity a solve computes. Not `threads`:
// both solvers give the same result bit for bit on any number of threads
// (tests/solver/checkpoint_test.cpp), so a run may resume on another machine.
uint64_t OptionsFingerprint(const SolverOptions& options);

}  // namespace hrad
