// Deterministic random numbers whose sequence is fixed by this code alone (the
// standard library's distributions differ between implementations, and
// generated scenes and sample patterns must be the same bytes everywhere).
#pragma once

#include <cstdint>

namespace hrad {

// SplitMix64 (Steele, Lea, Flood 2014): small state, good enough statistics,
// and cheap to derive independent streams from (seed, stream) pairs.
class Rng {
 public:
  explicit Rng(uint64_t seed, uint64_t stream = 0)
      : state_(seed * 0x9E3779B97F4A7C15ull ^ (stream + 0xD1B54A32D192ED03ull) * 0xBF58476D1CE4E5B9ull) {
    Next();
  }
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1), 24 bits of mantissa.
  float Uniform() { return static_cast<float>(Next() >> 40) * 0x1.0p-24f; }
  double UniformDouble() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  float Range(float lo, float hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n). REQUIRES: n > 0.
  uint32_t Below(uint32_t n) { return static_cast<uint32_t>((Next() >> 32) * n >> 32); }

 private:
  uint64_t state_;
};

}  // namespace hrad
