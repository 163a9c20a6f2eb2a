// A PageStore in an LMDB environment: one folder (data.mdb, lock.mdb), one
// named database per PageKind (named by PageKindName, uint32 integer keys).
// Flags, durability and disk-full handling are explained in doc/storage.md.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "hrad/status.h"
#include "storage/page_store.h"

namespace hrad::storage {

struct LmdbOptions {
  uint64_t initial_map_bytes = 64 << 20;  // the map of a fresh store; grown on demand
  uint64_t max_map_bytes = 1ull << 40;    // the map never grows beyond: then kNoSpace
  bool create = true;                     // create the folder and the store when missing
  // false: commits are not flushed (MDB_NOSYNC | MDB_MAPASYNC), for a cache
  // that may be lost: kill -9 still loses nothing committed, but after a
  // power loss or kernel crash the store may be damaged and must be made
  // again. The solver's link branches use it; checkpoints never.
  bool durable = true;
};

// Opens (or, with create, creates) the store in `folder`. Errors name the
// folder: a missing folder or one holding no LMDB data when !create
// (kInvalidInput), a non-empty folder without a store when create
// (kInvalidInput: a store is never created among someone's files), data.mdb
// that is not LMDB (kCorrupt), another LMDB version (kUnsupported).
// Stale reader slots left by killed processes are cleared on open.
Expected<std::unique_ptr<PageStore>> OpenLmdbPageStore(const std::string& folder, const LmdbOptions& options = {});

}  // namespace hrad::storage
