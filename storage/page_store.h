// PageStore: the interface every page store implements (LMDB on disk, memory
// for tests, a fault-injecting wrapper). It stores opaque bytes; what they mean
// (the page codec, checkpoints) lives above it.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hrad/status.h"

namespace hrad::storage {

enum class PageKind : uint8_t { kMeta = 1, kCheckpoint = 2, kElementSubtree = 3, kLinkBranch = 4, kChunk = 5 };
inline constexpr PageKind kAllPageKinds[] = {PageKind::kMeta, PageKind::kCheckpoint, PageKind::kElementSubtree,
                                             PageKind::kLinkBranch, PageKind::kChunk};

// "meta", "checkpoint", "element_subtree", "link_branch", "chunk"; "unknown"
// for a value outside the enum. Also the names of LMDB's named databases, so
// they are part of the on-disk format: never rename one.
const char* PageKindName(PageKind kind);

// A store of opaque encoded pages keyed by (kind, 32-bit id). One write
// transaction at a time; reads see committed data plus the open transaction's
// own writes.
//
// Not thread-safe: the caller serialises all calls, and BeginWrite, Put, Erase
// and Commit/Abort of one transaction happen on one thread (LMDB's writer lock
// belongs to a thread).
//
// Errors: any Put/Erase/Commit error aborts the open transaction, so the store
// then holds what the last successful Commit left. kRetry: the store repaired a
// transient condition (LMDB: its map was full and has been grown); redo the
// whole transaction from BeginWrite. kNoSpace: the disk, or the store's maximum
// size, is full. Messages name the store (see name()).
class PageStore {
 public:
  virtual ~PageStore() = default;

  // Opens a write transaction. expected_bytes: about how many bytes it will
  // Put, so the LMDB store can grow its map (and reserve disk) beforehand.
  // REQUIRES: no write transaction is open.
  virtual Status BeginWrite(uint64_t expected_bytes) = 0;
  // Inserts or replaces a page. REQUIRES: in a write transaction.
  virtual Status Put(PageKind kind, uint32_t id, std::span<const uint8_t> bytes) = 0;
  // Removes a page; an absent page is ok. REQUIRES: in a write transaction.
  virtual Status Erase(PageKind kind, uint32_t id) = 0;
  // Atomic: all of the transaction or none of it. On any error the transaction
  // is aborted and the store holds what the last successful Commit left.
  // REQUIRES: in a write transaction. Closes it either way.
  virtual Status Commit() = 0;
  // Drops the open transaction's writes; no-op when none is open.
  virtual void Abort() = 0;

  // nullopt: no such page.
  virtual Expected<std::optional<std::vector<uint8_t>>> Get(PageKind kind, uint32_t id) const = 0;
  // Calls fn for every page of `kind` in increasing id order; stops at fn's
  // first error and returns it. `bytes` is valid only during the call (LMDB:
  // it points into the map). REQUIRES: fn does not write to the store.
  virtual Status ForEach(PageKind kind,
                         const std::function<Status(uint32_t id, std::span<const uint8_t> bytes)>& fn) const = 0;
  virtual Expected<uint64_t> PageCount(PageKind kind) const = 0;

  // Bytes the store occupies (LMDB: the data file's used pages, as of the last
  // commit; memory: the committed pages' bytes).
  virtual uint64_t bytes_used() const = 0;
  // For messages: the folder, or "memory store".
  virtual std::string name() const = 0;
  // Gives back the memory that reading and writing left mapped in the
  // process (LMDB: the file map's pages, which count in its RSS; the data
  // stays in the file and the page cache). Never loses data; may be called
  // inside a write transaction. Default: nothing to give back.
  virtual void ReleaseMemory() {}
};

// The prefix every storage message starts with: "store /x/y" for a store in a
// folder, "memory store" for the memory store.
std::string StoreLabel(const PageStore& store);

// "checkpoint page 12": how messages name one page.
std::string PageLabel(PageKind kind, uint32_t id);

}  // namespace hrad::storage
