// MemoryLimit: how much memory this process may use, as the operating
// system will enforce it, so that a solve can size itself before it starts
// instead of being killed half way (a farm's container, a `prlimit`, a
// machine smaller than the scene).
//
// The tightest of:
//   - the cgroup's hard limit: v2 `memory.max` of this process's cgroup and
//     of every cgroup above it, or v1 `memory.limit_in_bytes` (and
//     `memory.memsw.limit_in_bytes`) of its memory controller's cgroup;
//     shared with whatever else runs in that cgroup, which this does not
//     subtract (its page cache is reclaimable and would make it too low);
//   - the address-space limit (RLIMIT_AS, `prlimit --as`), which counts
//     mappings as well as resident pages;
//   - the machine's memory: MemAvailable of /proc/meminfo plus what this
//     process holds already (it is not available, being ours).
// Swap is not counted: a solve that swaps is not a solve that fits.
#pragma once

#include <cstdint>
#include <string>

namespace hrad {

struct MemoryLimit {
  uint64_t bytes = 0;  // 0: no limit could be read
  std::string source;  // what set it, for messages: "cgroup memory.max", ...
};

// Where the limits are read, replaceable for tests: a fake /proc and a fake
// /sys/fs/cgroup. `address_space_bytes` stands in for getrlimit(RLIMIT_AS)
// when set (0: ask the kernel; UINT64_MAX: no limit); `self_resident_bytes`
// for this process's VmRSS (0: read proc_root/self/status).
struct MemoryLimitSources {
  std::string proc_root = "/proc";
  std::string cgroup_root = "/sys/fs/cgroup";
  uint64_t address_space_bytes = 0;
  uint64_t self_resident_bytes = 0;
};

MemoryLimit FindMemoryLimit(const MemoryLimitSources& sources = {});

}  // namespace hrad
