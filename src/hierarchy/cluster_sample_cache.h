// A thread's cache of the clusters' visibility samples (Hierarchy::Samples).
//
// A cluster's samples are not stored (hierarchy.h: 13 bytes an input
// polygon in the halls) but drawn again for every link evaluated with the
// cluster at one end: a descent of the tree by area to each sample's
// polygon, its corners and its normal, 8 samples a cluster. Under a budget,
// where the polygons' normals are not kept either, that was 9% of a hall's
// solve (perf, CH under 64 MiB: Hierarchy::Samples with the normals it
// makes 6.1% of the samples, the descent 1.5%), and the same cluster ends
// many links in a row: a split's children against one emitter cluster, a
// cluster against a receiver's children.
//
// Direct-mapped on (the hierarchy's instance, the cluster), one table per
// thread (made on the thread's first use): no lock, and what a thread
// reads is what Samples() makes, the same floats, so the cache changes no
// result. The shooting solver uses it under a budget (in core the
// polygons' normals are kept, and the samples cost a third as much) and
// counts its slots with the clusters. A thread keeps its table until it
// ends (the pool's threads live as long as the process).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "hierarchy/hierarchy.h"

namespace hrad {

class ClusterSampleCache {
 public:
  // Clusters of more samples than this are drawn every time.
  static constexpr uint32_t kMaxSamples = 8;
  // A solve's slots in all, shared out among its threads: the bytes that a
  // budget counts do not depend on the thread count (a resumed solve may
  // run on another), nor exceed what the scene's clusters could fill, nor
  // a 64th of the budget (a power of two; 0 below 64 slots' worth).
  static constexpr uint32_t kMaxTotalSlots = 8192;
  static uint32_t TotalSlots(size_t clusters, size_t budget_bytes);
  static size_t SlotBytes();

  // The first min(sample_count, kMaxSamples) samples of `cluster`, as
  // hierarchy.Samples() makes them, from this thread's table of
  // `slots` slots (made, or made again, when its size is not `slots`);
  // valid on this thread until its next Get(). REQUIRES: slots > 0.
  // Thread-safe: every thread reads its own table.
  static std::span<const ClusterSample> Get(const Hierarchy& hierarchy, uint32_t cluster, uint32_t slots);
};

}  // namespace hrad
