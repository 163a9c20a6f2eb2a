// The shooting solver's link branches out of core (doc/storage.md, "Link
// branches"): under a budget the links below the cut-off are made and
// evaluated again in every shot; their transfers are written to the page
// store as a log of the shot, in the traversal's order, and the next shot
// reads that log back in the same order instead of evaluating them again.
//
// A transfer depends only on the places of its two ends (the transfer
// cache's premise), so one read back is exactly what its evaluation would
// give: paging changes the rays cast and the time, never the radiosity.
// Any entry is valid wherever it is found; a miss only costs the
// evaluation.
//
// The log's order: the traversal enters a position for every cluster and
// every input polygon it walks (the same sequence in every shot, since the
// cluster tree and the polygons do not change; a simplification view's
// clusters, simplified after the second shot, shift the positions after
// them: misses, not errors), and a link's children are
// evaluated while the traversal is at the position of their parent's
// receiver (its cluster or input polygon). Where the refinement goes is
// geometry (which end is split) and power (how deep), so a link is
// evaluated at the same position in every shot that makes it. The reader
// keeps only the current position's entries (the group), indexed by the
// ends' place keys; the log is read once per shot, front to back, and
// written once, front to back: pages of a few thousand transfers, no
// look-up that misses the disk. Two files (storage/page_log.h) take turns:
// the one the last shot wrote is read while the other is written.
//
// A file that fails (damaged, unwritable) turns paging off for the rest of
// the solve with a warning: the solve goes on evaluating, with the same
// result. A full one (its limit, or the disk) only ends that shot's log.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <memory>

#include "storage/page_log.h"

namespace hrad {

struct PagedTransfer {
  uint64_t receiver_key = 0, emitter_key = 0;  // the ends' place keys
  float unoccluded = 0.f, visibility = 1.f;
  uint32_t cost = 0;  // what evaluating it cost (point kernels + kRayCost x rays)
  uint8_t must_refine = 0;
  uint8_t receiver_seen = 0, emitter_seen = 0;  // Transfer::receiver_seen, emitter_seen
};

struct PagingStats {
  uint64_t lookups = 0, hits = 0;  // transfers asked for, found
  uint64_t transfers_read = 0;     // transfers decoded from pages
  uint64_t pages_written = 0;
  uint64_t full_shots = 0;  // shots whose log reached its file's limit (the rest evaluated next shot)
  uint64_t failures = 0;    // file errors (paging then stops)
  uint64_t peak_bytes = 0;  // the most the log held in memory (bytes(); within the reserve)
};

class TransferPages {
 public:
  // Transfers cheaper than this (point kernels + kRayCost x rays) are
  // evaluated again rather than logged: reading one back costs about a
  // point kernel.
  static constexpr uint32_t kMinCost = 4;
  // What a paging solve sets aside of its pools' budget for the log: the
  // group read back and the pages being decoded and encoded. A fixed share, so that the budget's decisions do not
  // depend on what the log holds (a resumed run starts with none).
  // At least kMinReserveBytes (the smallest pages and group); none, and no
  // paging, where that would be more than an eighth of the pools.
  static constexpr uint64_t kMinReserveBytes = 32 << 10;
  static uint64_t ReservedBytes(uint64_t pools_budget_bytes) {
    if (pools_budget_bytes < 8 * kMinReserveBytes) return 0;
    return std::max(pools_budget_bytes / 32, kMinReserveBytes);
  }

  // The two files in `folder` (which must exist; its owner removes them).
  // reserved_bytes: ReservedBytes() of the solve's pools' budget.
  // max_file_bytes: the most each file may hold (0: the disk's space).
  // Files that cannot be made leave paging off (failure() says why).
  TransferPages(const std::string& folder, uint64_t reserved_bytes, uint64_t max_file_bytes = 0);

  // A new shot: the pages the last one wrote are read from the start, and
  // this one's are written from id 0.
  void BeginShot();
  // The traversal is at `position` (increasing within a shot): the group
  // read back is this position's entries of the last shot's log.
  void Enter(uint32_t position);
  // The transfer of the link with these ends' place keys in the group, or
  // null.
  const PagedTransfer* Find(uint64_t receiver_key, uint64_t emitter_key);
  // Logs a transfer found at the current position. A file past its limit
  // (max_file_bytes, or the disk full) logs nothing more this shot: the
  // next shot reads what fit and evaluates the rest.
  void Record(const PagedTransfer& t);
  // Writes what is pending and commits the shot's pages. Never fails the solve.
  void Commit();

  bool enabled() const { return enabled_; }
  const PagingStats& stats() const { return stats_; }
  // Both files' pages and bytes, and the time spent in them.
  storage::StorageStats storage_stats() const;
  uint64_t file_bytes() const;
  // What the log holds in memory now: the group and its index, the pages
  // being read and written, the files' buffers.
  size_t bytes() const;
  // The first failure, for a warning ("" if none).
  const std::string& failure() const { return failure_; }
  // Entries a page holds (from the reserve), and the most a group keeps.
  size_t page_entries() const { return page_entries_; }
  size_t group_limit() const { return group_limit_; }

  // A page's bytes: the count, then the entries column by column (so that
  // the codec finds the columns' runs). Decode returns false on a page
  // whose size does not match its count.
  struct Entry {
    uint32_t position = 0;
    PagedTransfer t;
  };
  static void Encode(const std::vector<Entry>& entries, std::vector<uint8_t>& out);
  static bool Decode(const std::vector<uint8_t>& bytes, std::vector<Entry>& out);

 private:
  void Fail(const Status& status);
  void ClearGroup();
  void NotePeak() { stats_.peak_bytes = std::max<uint64_t>(stats_.peak_bytes, bytes()); }
  bool ReadNextPage();  // false: no more pages this shot
  void WritePage();
  static uint64_t Slot(uint64_t r, uint64_t e);

  // files_[reading_] is read this shot, the other written.
  std::unique_ptr<storage::PageLog> files_[2];
  int reading_ = 0;
  bool enabled_ = true;
  size_t page_entries_ = 0, group_limit_ = 0;
  // Reading: the decoded page and where in it the reader is.
  std::vector<Entry> page_;
  size_t at_ = 0;
  uint32_t position_ = 0;
  // The group and its open-addressing index (entry + 1; 0 empty).
  std::vector<PagedTransfer> group_;
  std::vector<uint32_t> index_;
  std::vector<uint32_t> used_slots_;  // the index's slots in use, to clear
  // Writing: the pending entries; a page's raw bytes (read or written).
  std::vector<Entry> out_;
  std::vector<uint8_t> raw_;
  bool full_ = false;  // this shot's file reached its limit: nothing more is logged
  PagingStats stats_;
  std::string failure_;
};

}  // namespace hrad
