// File-name helpers shared by every reader and writer, so that all agree on
// which names mean which format.
#pragma once

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>

namespace hrad {

// True if `path` ends with `extension` (e.g. ".glb"), ignoring ASCII case.
inline bool HasExtension(std::string_view path, std::string_view extension) {
  return path.size() >= extension.size() &&
         std::equal(extension.rbegin(), extension.rend(), path.rbegin(),
                    [](unsigned char a, unsigned char b) { return std::tolower(a) == std::tolower(b); });
}

}  // namespace hrad
