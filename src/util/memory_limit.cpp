#include "util/memory_limit.h"

#include <sys/resource.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <string_view>
#include <vector>

namespace hrad {
namespace {

// A limit at or above this is "none": cgroup v1 writes 2^63 rounded down to a
// page for an unlimited group, and no machine has 4 EiB.
constexpr uint64_t kUnlimited = uint64_t{1} << 62;

bool ReadText(const std::string& path, std::string& text) {
  std::ifstream in(path);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  text = s.str();
  return true;
}

// A file holding one number ("max" or a number above kUnlimited: none).
uint64_t ReadLimitFile(const std::string& path) {
  std::string text;
  if (!ReadText(path, text)) return 0;
  const size_t begin = text.find_first_not_of(" \t\n");
  if (begin == std::string::npos || text.compare(begin, 3, "max") == 0) return 0;
  uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data() + begin, text.data() + text.size(), value);
  if (ec != std::errc() || value == 0 || value >= kUnlimited) return 0;
  return value;
}

// "Key:   123 kB" in a /proc file, in bytes (0 if absent).
uint64_t ReadKibField(const std::string& path, std::string_view key) {
  std::string text;
  if (!ReadText(path, text)) return 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.size() <= key.size() || line.compare(0, key.size(), key) != 0 || line[key.size()] != ':') continue;
    const size_t begin = line.find_first_not_of(" \t", key.size() + 1);
    if (begin == std::string::npos) return 0;
    uint64_t kib = 0;
    const auto [end, ec] = std::from_chars(line.data() + begin, line.data() + line.size(), kib);
    return ec == std::errc() ? kib * 1024 : 0;
  }
  return 0;
}

// The folders from `path` (a cgroup path, "/a/b") up to the root: "/a/b",
// "/a", "". A limit set on any of them holds for this process.
std::vector<std::string> SelfAndAncestors(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  if (path == "/") path.clear();
  std::vector<std::string> out;
  for (;;) {
    out.push_back(path);
    if (path.empty()) break;
    const size_t slash = path.rfind('/');
    path = slash == std::string::npos ? std::string() : path.substr(0, slash);
  }
  return out;
}

void Tighten(MemoryLimit& limit, uint64_t bytes, const std::string& source) {
  if (bytes == 0 || (limit.bytes != 0 && limit.bytes <= bytes)) return;
  limit.bytes = bytes;
  limit.source = source;
}

void CgroupLimits(const MemoryLimitSources& s, MemoryLimit& limit) {
  std::string text;
  if (!ReadText(s.proc_root + "/self/cgroup", text)) return;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    // hierarchy-id:controllers:path
    const size_t first = line.find(':'), second = first == std::string::npos ? first : line.find(':', first + 1);
    if (second == std::string::npos) continue;
    const std::string controllers = line.substr(first + 1, second - first - 1);
    const std::string path = line.substr(second + 1);
    if (controllers.empty()) {  // v2, the unified hierarchy
      for (const std::string& dir : SelfAndAncestors(path)) {
        const std::string where = " (" + (dir.empty() ? std::string("/") : dir) + ")";
        Tighten(limit, ReadLimitFile(s.cgroup_root + dir + "/memory.max"), "cgroup memory.max" + where);
        Tighten(limit, ReadLimitFile(s.cgroup_root + dir + "/memory.high"), "cgroup memory.high" + where);
      }
      continue;
    }
    bool memory = false;
    std::istringstream names(controllers);
    for (std::string name; std::getline(names, name, ',');) memory |= name == "memory";
    if (!memory) continue;
    // v1: the memory controller's own mount. In a container the path may
    // name the host's view while the mount shows the container's group at
    // its root: its ancestors include the root, read last.
    for (const std::string& dir : SelfAndAncestors(path)) {
      const std::string folder = s.cgroup_root + "/memory" + dir;
      const std::string where = " (" + (dir.empty() ? std::string("/") : dir) + ")";
      Tighten(limit, ReadLimitFile(folder + "/memory.limit_in_bytes"), "cgroup memory.limit_in_bytes" + where);
      Tighten(limit, ReadLimitFile(folder + "/memory.memsw.limit_in_bytes"),
              "cgroup memory.memsw.limit_in_bytes" + where);
    }
  }
}

}  // namespace

MemoryLimit FindMemoryLimit(const MemoryLimitSources& s) {
  MemoryLimit limit;
  CgroupLimits(s, limit);

  const uint64_t resident =
      s.self_resident_bytes > 0 ? s.self_resident_bytes : ReadKibField(s.proc_root + "/self/status", "VmRSS");
  uint64_t address_space = s.address_space_bytes;
  if (address_space == 0) {
    rlimit r{};
    if (getrlimit(RLIMIT_AS, &r) == 0 && r.rlim_cur != RLIM_INFINITY) address_space = static_cast<uint64_t>(r.rlim_cur);
  }
  if (address_space > 0 && address_space < kUnlimited) {
    // What is mapped and not resident (libraries, thread stacks, reserved
    // blocks) takes address space a resident byte does not: the limit as
    // resident bytes is what is left of it now, plus what we hold.
    const uint64_t mapped = ReadKibField(s.proc_root + "/self/status", "VmSize");
    const uint64_t left = address_space > mapped ? address_space - mapped : 0;
    Tighten(limit, std::max<uint64_t>(left + resident, 1), "the address-space limit (RLIMIT_AS)");
  }

  const uint64_t available = ReadKibField(s.proc_root + "/meminfo", "MemAvailable");
  if (available > 0) Tighten(limit, available + resident, "the machine's available memory");
  return limit;
}

}  // namespace hrad
