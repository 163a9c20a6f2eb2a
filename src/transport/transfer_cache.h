// A bounded, lossy cache of directed transfers. The shooting solver
// evaluates a link again (the form factor's contour integral and the
// visibility rays, 80% of a hall's solve) when it was not stored: below the
// memory cut-off, or from a source, every iteration; and its links are
// directed, so a pair of nodes that exchange light both ways is evaluated
// twice, at two places of the traversal far apart. Either is answered here
// when the first evaluation is still in the cache (the reverse through
// reciprocity, A'_r K_rs = A'_s K_sr).
//
// Direct-mapped: a slot per hash of the pair, overwritten on collision, so
// its memory is fixed (16 bytes a slot) and counted against the budget.
// Keyed by a 64-bit hash of the two nodes' place keys (cluster ids,
// Hierarchy::PlaceKey for elements), which survive elements being
// collapsed and made again under other ids.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

namespace hrad {

struct CachedTransfer {
  float unoccluded;
  float visibility;
  bool must_refine;
};

class TransferCache {
 public:
  // `slots` is rounded down to a power of two; 0 disables the cache.
  explicit TransferCache(size_t slots);
  // The transfer stored for (receiver, emitter) keys, if it is still here.
  std::optional<CachedTransfer> Find(uint64_t receiver_key, uint64_t emitter_key) const;
  void Store(uint64_t receiver_key, uint64_t emitter_key, const CachedTransfer& t);
  size_t bytes() const { return slots_.capacity() * sizeof(Slot); }
  uint64_t hits() const { return hits_; }

 private:
  struct Slot {
    uint64_t key = 0;  // 0: empty
    float unoccluded = 0.f;
    float visibility = 0.f;  // negative: must_refine, magnitude the visibility
  };
  static uint64_t Key(uint64_t r, uint64_t e);
  std::vector<Slot> slots_;
  uint64_t mask_ = 0;
  mutable uint64_t hits_ = 0;
};

}  // namespace hrad
