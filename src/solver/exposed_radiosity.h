// What a cluster sends through one link: its contents' mean radiosity,
// scaled to the parts of it that the link's unblocked visibility rays left
// from (Transfer::receiver_seen / emitter_seen, kept on the link).
//
// A cluster's radiosity is the area mean over all its polygons, but a link
// exchanges light only with the parts of it that face the other end and are
// not hidden by the rest of it: the tops and outer faces, lit, rather than
// the undersides and the faces turned inwards, dark. Sent at the mean, the
// link took too little light: in a closed MH hall the solve's links carried
// 0.989 of the exact coupling of its own radiosity and those with a cluster
// at an end lost 1.4% of all the light a bounce (cluster <- cluster at
// 1.5-2 radii carried 0.71 of it; bench/link_coupling), and the hall
// absorbed 0.957 of what its lamps emit against 0.99 it should
// (bench/buried_light; doc/solver.md, "What a cluster sends").
//
// Each cluster's first eight samples (Hierarchy::Sample, stratified by
// area; their polygons found once, the clusters never change) get their
// polygons' radiosity (a scalar: the channels' sum) once a gather; a link's
// ratio is the mean over the samples its rays saw against the mean over
// all eight. With a uniform radiosity the ratio is exactly 1: the furnace
// and the levelled sums' unit pass are untouched.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "hierarchy/hierarchy.h"
#include "transport/transfer.h"

namespace hrad {

class ThreadPool;

class ExposedRadiosity {
 public:
  static constexpr uint32_t kSamples = Transfer::kSeenSamples;  // the bits of Transfer::receiver_seen

  // The samples' values from the elements' radiosity (indexed by element;
  // an input polygon's root element is its own index). Call before each
  // gather that reads Ratio().
  void Update(const Hierarchy& hierarchy, const std::vector<glm::vec3>& element_radiosity, ThreadPool& pool);

  // The factor on `cluster`'s mean radiosity for a link whose rays saw its
  // samples `seen` (bit k: sample k); 1 where nothing was seen or nothing
  // is known.
  float Ratio(uint32_t cluster, uint8_t seen) const {
    if (seen == 0 || cluster >= values_.size() || !(inverse_mean_[cluster] > 0.f)) return 1.f;
    const std::array<float, kSamples>& v = values_[cluster];
    float picked = 0.f;
    int count = 0;
    for (uint32_t k = 0; k < kSamples; ++k)
      if (seen >> k & 1u) picked += v[k], ++count;
    return picked / static_cast<float>(count) * inverse_mean_[cluster];
  }

  uint64_t bytes() const {
    return values_.capacity() * sizeof(values_[0]) + inverse_mean_.capacity() * sizeof(float) +
           polygons_.capacity() * sizeof(polygons_[0]);
  }

 private:
  std::vector<std::array<float, kSamples>> values_;       // per cluster, 0 past its sample count
  std::vector<float> inverse_mean_;                        // per cluster, 1 / the mean of its values (0: none)
  std::vector<std::array<uint32_t, kSamples>> polygons_;  // per cluster, its samples' polygons
};

}  // namespace hrad
