// What a link's transfer cost to find, in the shooting solver's units
// (ShootingSolver::cost_, the transfer cache's ranking, the link branches'
// log), and its one-byte code.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hrad {

// An occlusion ray costs about as much as this many point form factors
// (SH hall, 2 cores: 294 M kernels in the first 20 s of a solve at 8 MiB,
// about 15 M a second, against 2 to 3 M incoherent rays a second).
inline constexpr uint32_t kRayCost = 8;

// A link's cost in one byte: 4 log2(1 + cost), rounded, a quarter of an
// octave (the cache ranks by whole octaves).
inline uint8_t EncodeCost(uint64_t cost) {
  return static_cast<uint8_t>(std::min(255L, std::lround(4.0 * std::log2(1.0 + static_cast<double>(cost)))));
}
inline uint64_t DecodeCost(uint8_t code) { return static_cast<uint64_t>(std::exp2(code / 4.0) - 1.0); }

}  // namespace hrad
