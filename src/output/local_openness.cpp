#include "output/local_openness.h"

#include <array>
#include <bit>

#include "geometry/cosine_direction.h"
#include "util/random.h"

namespace hrad {

namespace {

// The point's coordinates' bits, combined: the same rays for the same point.
uint64_t PointSeed(glm::vec3 x) {
  uint64_t h = 0;
  for (int i = 0; i < 3; ++i) h = Rng(h ^ std::bit_cast<uint32_t>(x[i]), static_cast<uint64_t>(i)).Next();
  return h;
}

}  // namespace

float LocalOpenness(const Visibility& visibility, glm::vec3 x, glm::vec3 n, float reach) {
  if (!(reach > 0.f)) return 1.f;
  const geometry::TangentFrame frame = geometry::FrameAbout(n);
  Rng rng(PointSeed(x));
  constexpr int kSide = 4;
  static_assert(kSide * kSide == kOpennessRays);
  std::array<Segment, kOpennessRays> segments;
  for (int i = 0; i < kSide; ++i)
    for (int j = 0; j < kSide; ++j) {
      const float r1 = (static_cast<float>(i) + rng.Uniform()) / kSide;
      const float r2 = (static_cast<float>(j) + rng.Uniform()) / kSide;
      segments[static_cast<size_t>(i * kSide + j)] = {x, x + reach * geometry::CosineDirection(n, frame, r1, r2)};
    }
  std::array<uint8_t, kOpennessRays> open{};
  visibility.TestSegmentsSerial(segments, open);
  int count = 0;
  for (uint8_t o : open) count += o;
  return static_cast<float>(count) / static_cast<float>(kOpennessRays);
}

}  // namespace hrad
