// A PageStore in memory (std::map per kind), with the same transaction
// semantics as the LMDB store: Abort undoes, Commit publishes. For tests and
// for runs that need no store on disk. Never returns kRetry or kNoSpace.
#pragma once

#include <memory>

#include "storage/page_store.h"

namespace hrad::storage {

// name() is "memory store".
std::unique_ptr<PageStore> NewMemoryPageStore();

}  // namespace hrad::storage
