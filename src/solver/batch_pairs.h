// The pairs of one batch of fresh links (ShootingSolver::EvaluateFresh): a
// pair key -> link table made anew for every batch, some 20,000 batches a
// second. An std::unordered_map cost a node allocation per link and a
// memset of its whole bucket array per batch (after a large batch grew it,
// every small one after it), on the traversal's own thread. This is a flat
// table with linear probing: Reset() forgets every entry at once (a stamp),
// and its slots are allocated only when a batch needs more of them
// (never given back: the budget counts them, bytes()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace hrad {

class BatchPairs {
 public:
  // Empties the table, with room for `entries` without a growth.
  // A batch uses the first `want` slots only (a power of two, twice its
  // entries): a small batch after a large one probes a few cache lines, not
  // the large one's table (2% of the traversal's thread on CH).
  void Reset(size_t entries) {
    size_t want = 16;
    while (want < 2 * entries) want *= 2;
    mask_ = want - 1;
    if (slots_.size() < want) {
      slots_.assign(want, Slot{});
      stamp_ = 1;
      return;
    }
    if (++stamp_ == 0) {  // wrapped: every slot's stamp is cleared once
      for (Slot& s : slots_) s.stamp = 0;
      stamp_ = 1;
    }
  }
  // The link under `key`, if the batch holds one.
  std::optional<uint32_t> Find(uint64_t key) const {
    for (size_t i = Home(key);; i = (i + 1) & mask_) {
      const Slot& s = slots_[i];
      if (s.stamp != stamp_) return std::nullopt;
      if (s.key == key) return s.link;
    }
  }
  // REQUIRES: fewer entries since Reset() than it was given, and `key` not
  // in the table.
  void Insert(uint64_t key, uint32_t link) {
    size_t i = Home(key);
    while (slots_[i].stamp == stamp_) i = (i + 1) & mask_;
    slots_[i] = {key, link, stamp_};
  }
  size_t bytes() const { return slots_.capacity() * sizeof(Slot); }
  // The slots, for checkpoints (which keep what the budget counted).
  size_t slot_count() const { return slots_.size(); }
  void Reserve(size_t slots) { slots_.assign(slots, Slot{}), stamp_ = 1, mask_ = slots > 0 ? slots - 1 : 0; }

 private:
  struct Slot {
    uint64_t key = 0;
    uint32_t link = 0;
    uint32_t stamp = 0;  // the entry is in the table while it is stamp_
  };
  size_t Home(uint64_t key) const { return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 32) & mask_; }

  std::vector<Slot> slots_;
  size_t mask_ = 0;  // this batch's slots - 1 (Reset)
  uint32_t stamp_ = 1;
};

}  // namespace hrad
