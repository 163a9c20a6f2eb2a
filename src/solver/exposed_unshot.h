// What a cluster shoots through one link in the shooting solver: its mean
// unshot radiosity scaled to the samples that the link's unblocked
// visibility rays left from (Transfer::emitter_seen, kept per link). The
// standard solver's twin is solver/exposed_radiosity.h, which says why: a
// cluster's value is the mean over all its polygons, but a link exchanges
// light only with the parts of it that face the other end and are not
// hidden by the rest of it (lit tops and outer faces, not dark undersides).
//
// The ratio is the mean of the seen samples' values over the mean of all
// of a cluster's first kSamples samples (Hierarchy::SamplePlaces), each
// value the channel sum of its polygon's unshot radiosity (the texture
// root's, which never leaves memory). Exactly 1 where the unshot radiosity
// is uniform, or where nothing was seen.
//
// Out of core the clusters' values are not all kept: 8 bytes a cluster
// would be 4 bytes an input polygon in the halls (0.5 clusters a polygon),
// above the floor of what a budget must hold (doc/storage.md, "The
// floor"). They are found when a link first needs them in a shot and kept
// in a direct-mapped table of `slots` (16 bytes each); in core the table
// has a slot a cluster. The values, and so the ratios, do not depend on
// the table's size: only how often they are found again does.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "hierarchy/hierarchy.h"
#include "transport/transfer.h"

namespace hrad {

class ExposedUnshot {
 public:
  static constexpr uint32_t kSamples = Transfer::kSeenSamples;
  static constexpr size_t kSlotBytes = 16;

  // A table of `slots` slots (0: one a cluster) for `clusters` clusters.
  void Reset(size_t clusters, size_t slots);
  // The slots under a budget: a 64th of it, at most one a cluster, at
  // least one.
  static size_t SlotsFor(size_t clusters, size_t budget_bytes);
  // The unshot radiosity changed (a new shot): every kept value is stale.
  void NewShot() { ++generation_; }

  // The factor on `cluster`'s mean unshot radiosity for a link whose rays
  // saw its samples `seen` (bit k: sample k; 0: 1). `unshot(polygon)` gives
  // an input polygon's unshot radiosity. Not thread-safe (it fills the table).
  template <class UnshotOfPolygon>
  float Ratio(const Hierarchy& hierarchy, uint32_t cluster, uint8_t seen, const UnshotOfPolygon& unshot) {
    if (seen == 0 || slots_.empty()) return 1.f;
    const uint32_t n = std::min(hierarchy.sample_count(cluster), kSamples);
    Slot& s = slots_[cluster < slots_.size() ? cluster : cluster % slots_.size()];
    if (s.cluster != cluster || s.generation != generation_) {
      ++finds_;
      std::array<SamplePlace, kSamples> places;
      std::array<float, kSamples> values{};
      hierarchy.SamplePlaces(cluster, places);
      for (uint32_t k = 0; k < n; ++k) {
        const glm::vec3 u = unshot(places[k].polygon);
        values[k] = u.x + u.y + u.z;
      }
      Fill(s, cluster, values, n);
    }
    return RatioOf(s, seen, n);
  }

  size_t bytes() const { return slots_.capacity() * sizeof(Slot); }
  uint64_t finds() const { return finds_; }  // the clusters' values found (a miss of the table each)

 private:
  struct Slot {
    uint32_t cluster = 0;
    uint32_t generation = 0;  // 0: never filled
    // Per sample, its value over the largest one, square-rooted and in
    // 255ths (so that values far below the largest keep some precision);
    // all 0 where every value is 0.
    std::array<uint8_t, kSamples> value{};
  };
  static_assert(sizeof(Slot) == kSlotBytes);
  void Fill(Slot& s, uint32_t cluster, const std::array<float, kSamples>& values, uint32_t n) const;
  static float RatioOf(const Slot& s, uint8_t seen, uint32_t n);

  std::vector<Slot> slots_;
  uint32_t generation_ = 1;
  uint64_t finds_ = 0;
};

}  // namespace hrad
