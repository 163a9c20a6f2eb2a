#include "solver/exposed_unshot.h"

#include <algorithm>
#include <cmath>

namespace hrad {

void ExposedUnshot::Reset(size_t clusters, size_t slots) {
  slots_.assign(slots == 0 ? clusters : std::min(slots, clusters), Slot{});
  generation_ = 1;
}

size_t ExposedUnshot::SlotsFor(size_t clusters, size_t budget_bytes) {
  return std::clamp<size_t>(budget_bytes / 64 / kSlotBytes, 1, std::max<size_t>(clusters, 1));
}

void ExposedUnshot::Fill(Slot& s, uint32_t cluster, const std::array<float, kSamples>& values, uint32_t n) const {
  s.cluster = cluster;
  s.generation = generation_;
  float largest = 0.f;
  for (uint32_t k = 0; k < n; ++k) largest = std::max(largest, values[k]);
  s.value.fill(0);
  if (!(largest > 0.f)) return;
  for (uint32_t k = 0; k < n; ++k) {
    const float q = std::sqrt(std::max(values[k], 0.f) / largest);
    s.value[k] = static_cast<uint8_t>(std::lround(255.f * std::min(q, 1.f)));
  }
}

float ExposedUnshot::RatioOf(const Slot& s, uint8_t seen, uint32_t n) {
  // Decoded: (q / 255)^2; the common 255^-2 cancels in the ratio. A sample
  // whose value is 0 (a dark one) counts.
  float all = 0.f, picked = 0.f;
  int count_picked = 0;
  for (uint32_t k = 0; k < n; ++k) {
    const float v = static_cast<float>(s.value[k]) * static_cast<float>(s.value[k]);
    all += v;
    if (seen >> k & 1u) picked += v, ++count_picked;
  }
  if (!(all > 0.f) || count_picked == 0) return 1.f;
  return picked / static_cast<float>(count_picked) / (all / static_cast<float>(n));
}

}  // namespace hrad
