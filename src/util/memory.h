// The process's memory as the operating system counts it, to check the
// solver's own allocation accounting against.
#pragma once

#include <cstdint>

namespace hrad {

// Peak resident set size of this process so far, in bytes (getrusage).
uint64_t PeakRssBytes();
// Resident bytes of file-backed and shared mappings now (/proc/self/statm's
// "shared": the binary's libraries, and mapped files such as a page
// store's); 0 where it cannot be read. Cheap: one small read.
uint64_t SharedResidentBytes();
// Gives the heap's free pages back to the operating system (glibc's
// malloc_trim; nothing elsewhere). Freed memory otherwise stays resident,
// and a phase that allocates through mmap instead of the heap (Embree's
// BVH build) adds to it rather than reusing it.
void ReturnFreeMemory();

}  // namespace hrad
