#include "output/local_openness.h"

#include <algorithm>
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

void FarView::Cast(const Visibility& visibility, uint32_t self, glm::vec3 x, glm::vec3 n, float touching,
                   float largest_reach, const FarLight& light, uint64_t* rays) {
  met_.clear();
  count_.fill(0);
  if (!(largest_reach > 0.f)) return;
  const geometry::TangentFrame frame = geometry::FrameAbout(n);
  Rng rng(PointSeed(x));
  constexpr int kSide = 4;
  static_assert(kSide * kSide == kOpennessRays);
  // Rays leave from a visibility offset along themselves, as segments do.
  const float offset = visibility.offset();
  std::array<Ray, kOpennessRays> first;
  for (int i = 0; i < kSide; ++i)
    for (int j = 0; j < kSide; ++j) {
      const float r1 = (static_cast<float>(i) + rng.Uniform()) / kSide;
      const float r2 = (static_cast<float>(j) + rng.Uniform()) / kSide;
      const glm::vec3 d = geometry::CosineDirection(n, frame, r1, r2);
      first[static_cast<size_t>(i * kSide + j)] = Ray{x + offset * d, d};
    }
  // Most points see nothing within the reach: short segments, which cost
  // what the closest hits beyond it would several times over, tell them.
  std::array<Segment, kOpennessRays> segments;
  for (size_t i = 0; i < first.size(); ++i) segments[i] = {x, x + largest_reach * first[i].direction};
  std::array<uint8_t, kOpennessRays> open{};
  visibility.TestSegmentsSerial(segments, open);
  uint64_t cast = kOpennessRays;
  for (size_t i = 0; i < first.size(); ++i) {
    if (open[i]) {  // nothing within the largest reach: taken to bring 1, uncast
      met_.push_back({largest_reach, 1.f});
      ++count_[i];
      continue;
    }
    const glm::vec3 d = first[i].direction;
    float from = offset;  // where the ray that found `hit` left, along d from x
    Hit hit;
    visibility.IntersectSerial(std::span<const Ray>(&first[i], 1), std::span<Hit>(&hit, 1));
    ++cast;
    for (int step = 0; hit.hit(); ++step) {
      const float t = from + hit.t;
      const float l = hit.polygon != self ? light(hit, x + t * d, d) : -1.f;
      if (hit.polygon != self && (l >= 0.f || t >= touching)) {
        met_.push_back({t, l});
        ++count_[i];
        if (t >= largest_reach && l >= 0.f) break;  // the far surface of every reach
      }
      if (step + 1 == kOpennessSteps) break;
      from = t + offset;
      const Ray next{x + from * d, d};
      visibility.IntersectSerial(std::span<const Ray>(&next, 1), std::span<Hit>(&hit, 1));
      ++cast;
    }
  }
  if (rays != nullptr) *rays += cast;
}

float FarView::Openness(float reach) const {
  double all = 0.0, open = 0.0;
  size_t k = 0;
  for (size_t i = 0; i < count_.size(); ++i) {
    bool blocked = false;
    float weight = 0.f;
    const size_t end = k + count_[i];
    for (; k < end; ++k) {
      const Met& m = met_[k];
      if (m.t < reach) {
        blocked = true;  // a near surface: what is beyond it is what it hides
      } else if (m.light >= 0.f) {
        weight = m.light;  // the first surface facing the ray beyond the reach
        break;
      }
    }
    k = end;
    all += static_cast<double>(weight);
    if (!blocked) open += static_cast<double>(weight);
  }
  return all > 0.0 ? static_cast<float>(open / all) : 1.f;
}

}  // namespace hrad
