// The shooting solver's link branches out of core (doc/storage.md,
// "Link branches"): the transfers of the links a refinement made below a
// link, written to the page store when they were evaluated, and read back
// instead of evaluated again when the link is refined once more after its
// children left memory (below the memory cut-off, or removed and needed
// again). A transfer depends only on the places of its two ends (the
// transfer cache's premise), so a branch read back gives exactly what its
// evaluation would: paging changes the rays cast and the time, never the
// radiosity.
//
// A page holds the children of one link, keyed by a 32-bit hash of the
// link's two place keys (both recorded in the page: a page of another link
// under the same hash is a miss and is overwritten). Only branches whose
// evaluation costs more than reading them back are written (kMinCost).
//
// Pages are written in transactions of about kTransactionBytes, the last
// one committed at the end of each iteration (Commit()), before a
// checkpoint's: one write transaction at a time. A store that fails (full, damaged) turns paging
// off for the rest of the solve with a warning: the solve goes on in core,
// with the same result.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "storage/paged_store.h"

namespace hrad {

struct PagedTransfer {
  uint64_t receiver_key = 0, emitter_key = 0;  // the ends' place keys
  float unoccluded = 0.f, visibility = 1.f;
  uint32_t cost = 0;  // what evaluating it cost (point kernels + kRayCost x rays)
  uint8_t must_refine = 0;
};

struct PagingStats {
  uint64_t lookups = 0, hits = 0;     // branch pages asked for, found
  uint64_t transfers_read = 0;        // transfers taken from pages
  uint64_t pages_written = 0;
  uint64_t failures = 0;              // store errors (paging then stops)
};

class TransferPages {
 public:
  // Reading a page back (an LMDB look-up and a small zstd frame) costs
  // about as much as evaluating this many cost units (measured: see
  // doc/storage.md); cheaper branches are evaluated again.
  static constexpr uint64_t kMinCost = 64;

  // mapped_limit_bytes: how much of the store may stay mapped in the
  // process (its share of the memory budget) before it is given back.
  TransferPages(storage::PagedStore& store, uint64_t mapped_limit_bytes);

  // The stored children of the link with these ends' place keys; false if
  // none (or paging is off).
  bool Find(uint64_t parent_receiver, uint64_t parent_emitter, std::vector<PagedTransfer>& out);
  // Writes (replaces) the page of that link's children, in the iteration's
  // transaction.
  void Write(uint64_t parent_receiver, uint64_t parent_emitter, std::span<const PagedTransfer> children);
  // Commits the iteration's pages. Never fails the solve.
  void Commit();

  // The caller found this many of the transfers it asked for in a page.
  void NoteTransfersRead(uint64_t n) { stats_.transfers_read += n; }
  bool enabled() const { return enabled_; }
  const PagingStats& stats() const { return stats_; }
  // The first failure, for a warning ("" if none).
  const std::string& failure() const { return failure_; }

 private:
  static uint32_t PageId(uint64_t r, uint64_t e);
  void Fail(const Status& status);

  // Commits and gives the store's mapped memory back every so often: the
  // pages read and written stay mapped in the process until then (LMDB's
  // map counts in the RSS the budget bounds).
  // Pages go to random places of the store's B-tree, so a transaction
  // dirties about a 4 KiB leaf per page it puts, and look-ups map the
  // B-tree's pages: both stay mapped (in the RSS) until given back. So
  // transactions are small, and every kLookupsPerCheck look-ups or commits
  // the mapped bytes are read (/proc/self/statm) and given back past the
  // limit (SH at 6 MiB with 4 MiB transactions and a release every 2,048
  // look-ups: 137 MiB peak RSS against 29 MiB in core).
  static constexpr uint64_t kTransactionBytes = 1 << 20;
  static constexpr uint64_t kLookupsPerCheck = 256;
  void CommitTransaction();
  void BoundMappedMemory();

  storage::PagedStore& store_;
  bool enabled_ = true;
  uint64_t transaction_bytes_ = 0, lookups_since_check_ = 0;
  uint64_t mapped_limit_ = 0, shared_baseline_ = 0;
  bool in_transaction_ = false;
  PagingStats stats_;
  std::string failure_;
  std::vector<uint8_t> raw_;
};

}  // namespace hrad
