// A bounded, lossy cache of directed transfers. The shooting solver
// evaluates a link again (the form factor's contour integral and the
// visibility rays, 80% of a hall's solve) when it was not stored: below the
// memory cut-off, or from a source, every iteration; and its links are
// directed, so a pair of nodes that exchange light both ways is evaluated
// twice, at two places of the traversal far apart. Either is answered here
// when the first evaluation is still in the cache (the reverse through
// reciprocity, A'_r K_rs = A'_s K_sr). So is a link between overlapping
// nodes, which is only known from its children, refined blind: its
// measured coefficient is kept with the cost of its whole subtree.
//
// Direct-mapped: a slot per hash of the pair, so its memory is fixed (20
// bytes a slot) and counted against the budget. On a collision the slot
// keeps the dearer transfer (its cost class, log2 of what evaluating it
// again costs, in the key's top bits): a transfer's cost runs from 4 point
// kernels to the whole subtree of a link refined blind (and, before the
// near field's contour integral, about 1,700 for a pair that touches), and
// a small cache that every cheap pair overwrote would hold none of the
// dear ones by the next iteration. Transfers never go stale (keys
// name places, and a place's geometry and visibility seed do not change),
// so a slot may keep its pair for the whole solve.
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
  bool overlap_measured = false;  // HierLink::overlap_measured
  uint8_t receiver_seen = 0, emitter_seen = 0;  // Transfer::receiver_seen, emitter_seen
  // From Find(): what finding it again would cost, at least (the lower
  // bound of the cost class it was stored with; 0 for class 0).
  uint64_t cost = 0;
};

class TransferCache {
 public:
  // `slots` is rounded down to a power of two; 0 disables the cache.
  explicit TransferCache(size_t slots);
  // The transfer stored for (receiver, emitter) keys, if it is still here.
  std::optional<CachedTransfer> Find(uint64_t receiver_key, uint64_t emitter_key) const;
  // Starts loading the slot that Find() and Store() of the pair read: a
  // hall's cache is megabytes, so each Find() is a miss in the processor's
  // caches (95% of its time on the slot's load, perf 2026-12-24), and a
  // batch of fresh links prefetched first overlaps those misses.
  void Prefetch(uint64_t receiver_key, uint64_t emitter_key) const {
    if (!slots_.empty()) __builtin_prefetch(&slots_[Key(receiver_key, emitter_key) & mask_]);
  }
  // `cost`: what evaluating it again would cost, in any one unit (the
  // solver's: point kernels plus rays); a slot holding a dearer transfer
  // (by cost class) keeps it.
  void Store(uint64_t receiver_key, uint64_t emitter_key, const CachedTransfer& t, uint64_t cost);
  static constexpr size_t kSlotBytes = 20;
  size_t bytes() const { return slots_.capacity() * sizeof(Slot); }
  uint64_t hits() const { return hits_; }
  // Every slot, for checkpoints (util/state_archive.h).
  template <class Ar>
  void Archive(Ar& ar) {
    ar.Tag(0x43414348u);  // "CACH"
    ar.Vector(slots_);
    ar(mask_);
    ar(hits_);
    if constexpr (Ar::kLoading) {
      if (!slots_.empty() && mask_ != slots_.size() - 1) ar.Fail("the transfer cache's mask does not match its slots");
    }
  }

 private:
  static constexpr int kClassShift = 60;  // the key's top 4 bits: cost class
  static constexpr uint64_t kHashMask = (uint64_t{1} << kClassShift) - 1;
  // The key in two words: 20 bytes, not the 24 a 64-bit member's
  // alignment would make of it.
  struct Slot {
    uint32_t key_low = 0, key_high = 0;  // hash (low 60 bits, 0: empty) | cost class << 60
    float unoccluded = 0.f;  // sign bit set: overlap_measured, magnitude the coefficient
    float visibility = 0.f;  // negative: must_refine, magnitude the visibility
    uint8_t receiver_seen = 0, emitter_seen = 0;
    uint16_t unused = 0;
    uint64_t key() const { return static_cast<uint64_t>(key_high) << 32 | key_low; }
    void set_key(uint64_t k) { key_low = static_cast<uint32_t>(k), key_high = static_cast<uint32_t>(k >> 32); }
  };
  static_assert(sizeof(Slot) == kSlotBytes);
  static uint64_t Key(uint64_t r, uint64_t e);
  std::vector<Slot> slots_;
  uint64_t mask_ = 0;
  mutable uint64_t hits_ = 0;
};

}  // namespace hrad
