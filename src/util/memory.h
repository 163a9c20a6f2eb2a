// The process's memory as the operating system counts it, to check the
// solver's own allocation accounting against.
#pragma once

#include <cstdint>

namespace hrad {

// Peak resident set size of this process so far, in bytes (getrusage).
uint64_t PeakRssBytes();

}  // namespace hrad
