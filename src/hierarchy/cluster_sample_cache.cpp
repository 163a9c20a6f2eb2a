#include "hierarchy/cluster_sample_cache.h"

#include <algorithm>
#include <array>
#include <bit>
#include <vector>

namespace hrad {
namespace {

struct Slot {
  uint64_t owner = 0;  // Hierarchy::instance(); 0: empty
  uint32_t cluster = 0;
  uint32_t count = 0;
  std::array<ClusterSample, ClusterSampleCache::kMaxSamples> samples;
};

thread_local std::vector<Slot> t_slots;

}  // namespace

uint32_t ClusterSampleCache::TotalSlots(size_t clusters, size_t budget_bytes) {
  const size_t affordable = budget_bytes / 64 / SlotBytes();
  if (affordable == 0) return 0;
  return static_cast<uint32_t>(
      std::min({size_t{kMaxTotalSlots}, std::bit_ceil(std::max<size_t>(1, clusters)), std::bit_floor(affordable)}));
}

size_t ClusterSampleCache::SlotBytes() { return sizeof(Slot); }

std::span<const ClusterSample> ClusterSampleCache::Get(const Hierarchy& hierarchy, uint32_t cluster, uint32_t slots) {
  if (t_slots.size() != slots) {
    t_slots.assign(slots, Slot{});
    t_slots.shrink_to_fit();
  }
  // Consecutive clusters are neighbours in space (pre-order ids): the low
  // bits spread them over the slots.
  Slot& slot = t_slots[cluster % slots];
  if (slot.owner != hierarchy.instance() || slot.cluster != cluster) {
    slot.count = hierarchy.Samples(cluster, slot.samples);
    slot.owner = hierarchy.instance();
    slot.cluster = cluster;
  }
  return {slot.samples.data(), slot.count};
}

}  // namespace hrad
