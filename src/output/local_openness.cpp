#include "output/local_openness.h"

#include <array>
#include <bit>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

namespace hrad {

namespace {

// A hash of the point's float bits: the same rays for the same point.
uint64_t PointSeed(glm::vec3 x) {
  uint64_t h = 0x9E3779B97F4A7C15ull;
  for (int i = 0; i < 3; ++i) {
    h ^= std::bit_cast<uint32_t>(x[i]) + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
    h *= 0xBF58476D1CE4E5B9ull;
  }
  return h ^ (h >> 31);
}

float Unit(uint64_t& state) {
  state += 0x9E3779B97F4A7C15ull;
  uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return static_cast<float>((z ^ (z >> 31)) >> 40) * 0x1p-24f;
}

}  // namespace

float LocalOpenness(const Visibility& visibility, glm::vec3 x, glm::vec3 n, float reach) {
  if (!(reach > 0.f)) return 1.f;
  // A frame about the normal.
  const glm::vec3 a = std::abs(n.x) > 0.9f ? glm::vec3(0.f, 1.f, 0.f) : glm::vec3(1.f, 0.f, 0.f);
  const glm::vec3 t = glm::normalize(glm::cross(n, a));
  const glm::vec3 b = glm::cross(n, t);
  uint64_t state = PointSeed(x);
  constexpr int kSide = 4;
  static_assert(kSide * kSide == kOpennessRays);
  std::array<Segment, kOpennessRays> segments;
  for (int i = 0; i < kSide; ++i)
    for (int j = 0; j < kSide; ++j) {
      // Malley's method: a uniform point on the disk, lifted to the hemisphere.
      const float u = (static_cast<float>(i) + Unit(state)) / kSide;
      const float v = (static_cast<float>(j) + Unit(state)) / kSide;
      const float r = std::sqrt(u), phi = 2.f * std::numbers::pi_v<float> * v;
      const float z = std::sqrt(std::max(0.f, 1.f - u));
      const glm::vec3 d = r * std::cos(phi) * t + r * std::sin(phi) * b + z * n;
      segments[static_cast<size_t>(i * kSide + j)] = {x, x + reach * d};
    }
  std::array<uint8_t, kOpennessRays> open{};
  visibility.TestSegmentsSerial(segments, open);
  int count = 0;
  for (uint8_t o : open) count += o;
  return static_cast<float>(count) / static_cast<float>(kOpennessRays);
}

}  // namespace hrad
