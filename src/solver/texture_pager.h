// The radiosity textures out of core: chunks of polygons' textures
// (hierarchy/radiosity_texture.h) leave memory for a page store when the
// resident ones pass a cap, and are read back when the traversal uses them
// again. A shooting iteration walks every polygon once as a receiver, in
// the cluster hierarchy's depth-first order, and reads the unshot
// radiosity of the emitters it links to (mostly near the receiver), so the
// chunks in use at any time are few: those of the receivers being walked
// and of their neighbours.
//
// Eviction (Balance): when the resident chunks pass the cap, the least
// recently used ones leave until a quarter of the cap is free (a batch, so
// that each write transaction carries many pages). A chunk unchanged since
// it was read back leaves without a write. The chunks written leave memory
// only once their transaction committed: a store that fails (full,
// damaged on write) keeps them, turns paging off for the rest of the solve
// with a warning (failure()), and the solve goes on in core with the same
// result. A chunk that cannot be read back ends the solve
// (TextureBackingError, caught by the solver's Run).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hierarchy/radiosity_texture.h"
#include "storage/paged_store.h"

namespace hrad {

enum class EvictionPolicy : uint8_t {
  kLeastRecentlyUsed,  // the default (measured in doc/storage.md, "Radiosity textures")
  kOldestLoaded,       // first in, first out: for the comparison
};

// Whether a budgeted solve of `polygons` pages its textures, and how. The
// textures' share of the budget is a quarter: their roots' unshot values
// being shot (always in memory, 12 bytes a polygon) and chunks up to the rest, at
// least a floor where the roots take it all (the chunks in use at once are
// about those of a room and of the emitters linked to it: 16 chunks' worth
// of roots and a node each, at most a thirty-second of the budget; the
// budget counts the floor, so it comes from the links), and the store's pages
// that stay mapped in the process until given back (a quarter of the cap:
// a batch of evictions writes that much; and 64 KiB for its B-tree). Paged
// where that is less than all textures in memory, with more than
// kLeastChunks chunks.
struct TexturePagingPlan {
  bool page = false;
  uint64_t cap_bytes = 0, mapped_bytes = 0;
};
TexturePagingPlan PlanTexturePaging(uint64_t polygons, uint64_t budget_bytes);

class TexturePager final : public TextureBacking {
 public:
  // `textures` and `store` must outlive the pager; the pager attaches
  // itself to `textures` and detaches when destroyed (what is stored then
  // is lost: RadiosityTextures::LoadAll() first to keep it). cap_bytes: the
  // most resident chunk bytes after Balance(), less the shot cache's share.
  // mapped_limit_bytes: how much of the store may stay mapped in the process
  // before it is given back.
  // shot_cache_share: the part of the cap given to the textures' shot
  // cache (RadiosityTextures::set_shot_cache_entries), the chunks getting
  // the rest; 0 for a reader of radiosity alone (a solution's output).
  TexturePager(RadiosityTextures& textures, storage::PagedStore& store, uint64_t cap_bytes,
               uint64_t mapped_limit_bytes, EvictionPolicy policy = EvictionPolicy::kLeastRecentlyUsed,
               double shot_cache_share = kShotCacheShare);
  // An eighth of the cap. Measured (doc/storage.md, "The shot cache"): SH
  // under 6 MiB read back 50 K chunks without it, 26 K at an eighth, 29 K
  // at a quarter and 37 K at half (the cache's hits are the same from an
  // eighth on; what it takes from the chunks is read back instead).
  static constexpr double kShotCacheShare = 0.125;
  ~TexturePager() override;
  TexturePager(const TexturePager&) = delete;
  TexturePager& operator=(const TexturePager&) = delete;

  void Read(uint32_t chunk, std::vector<uint8_t>& bytes) override;
  // Evicts when the resident chunks pass the cap (never `keep`). Call
  // only where no reference into the textures is held.
  void Balance(uint32_t keep = kNoChunk) override;

  uint64_t cap_bytes() const { return cap_; }
  uint64_t mapped_limit_bytes() const { return mapped_limit_; }
  bool enabled() const { return enabled_; }
  const std::string& failure() const { return failure_; }
  uint64_t chunks_written() const { return chunks_written_; }
  uint64_t resident_peak_bytes() const { return resident_peak_; }
  // The store's traffic so far (chunks written and read back, bytes, time).
  const storage::StorageStats& store_stats() const { return store_.stats(); }

 private:
  void EvictBatch(uint32_t keep);
  bool WriteAndCommit(const std::vector<uint32_t>& dirty);
  void Fail(const Status& status);
  void BoundMappedMemory();

  RadiosityTextures& textures_;
  storage::PagedStore& store_;
  uint64_t cap_;
  uint64_t mapped_limit_, shared_baseline_;
  EvictionPolicy policy_;
  bool enabled_ = true;
  std::string failure_;
  uint64_t chunks_written_ = 0, resident_peak_ = 0, reads_since_check_ = 0;
  std::vector<uint64_t> loaded_at_;  // per chunk, when it was last read in (kOldestLoaded)
  uint64_t reads_ = 0;
  std::vector<uint8_t> bytes_;
};

}  // namespace hrad
