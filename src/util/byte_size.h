// Parsing a memory size given by a user ("512MiB", "2GiB", "1.5GB", "300000").
#pragma once

#include <cstdint>
#include <string_view>

#include "hrad/status.h"

namespace hrad {

// A number (decimal point allowed) and an optional unit: B; KiB MiB GiB TiB
// (powers of 1024, also written K M G T); KB MB GB TB (powers of 1000).
// Case-insensitive. Errors (kInvalidInput) name the text.
Expected<uint64_t> ParseByteSize(std::string_view text);

}  // namespace hrad
