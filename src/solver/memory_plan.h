// MemoryPlan: in core or out of core, for a solve given no budget (`hrad
// solve` without --memory, or `--memory auto`: the default).
//
// An in-core solve of a scene larger than the memory the process may use
// (util/memory_limit.h: a cgroup's limit, `prlimit --as`, the machine) is
// killed half way, its work lost. So such a scene is solved by the shooting
// solver under the budget that the limit leaves once the parts the budget
// does not cover are set aside (the visibility structure, the process
// itself), and a scene that cannot be solved even so is refused before any
// work, with the memory it would take. A scene that fits is solved in core
// exactly as before: the plan changes nothing where memory was never short.
//
// The in-core need is an estimate from the input polygons and epsilon,
// fitted to measured peaks (doc/storage.md, "The default budget"); the
// out-of-core figures are the budget's own accounting, checked against peak
// RSS on XL. Contract: PlanMemory is a pure function of its arguments.
#pragma once

#include <cstdint>

#include "hrad/solver.h"

namespace hrad {

struct MemoryPlan {
  enum class Kind {
    kInCore,     // the in-core estimate fits the limit (or there is none)
    kOutOfCore,  // shooting solver, --memory budget_bytes
    kTooLarge,   // not even out of core: least_limit_bytes > the limit
  };
  Kind kind = Kind::kInCore;
  uint64_t in_core_bytes = 0;      // estimated peak RSS of the in-core solve
  uint64_t budget_bytes = 0;       // kOutOfCore: the shooting solver's budget
  uint64_t least_limit_bytes = 0;  // the least limit an out-of-core solve runs under
};

// What a limit is used up to: the rest is slack for what no estimate sees
// (the allocator's fragmentation, the page cache of the stores' files,
// which a cgroup counts).
inline constexpr double kMemoryLimitShare = 0.85;

// `algorithm`: the solver an in-core solve would use. `limit_bytes` 0: no
// limit known, in core.
MemoryPlan PlanMemory(uint64_t input_polygons, double epsilon, Algorithm algorithm, uint64_t limit_bytes);

}  // namespace hrad
