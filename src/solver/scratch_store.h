// A page store the solver keeps for itself while it runs (link branches,
// solver/transfer_pages.h; radiosity texture chunks, solver/texture_pager.h):
// an LMDB store of its own, not flushed on commit (a cache: what is lost
// with a crash is made again or was in a checkpoint).
//
// In the temporary directory ($TMPDIR) its folder is named after the
// process (prefix, pid, random suffix) and removed with the store. A run
// killed with -9 cannot remove it, so Make() first removes the folders of
// the prefix whose process is gone: a farm that kills and resumes runs
// does not fill its disk with them.
#pragma once

#include <memory>
#include <string>

#include "storage/lmdb_page_store.h"
#include "storage/paged_store.h"

namespace hrad {

class ScratchStore {
 public:
  // A fresh store in the temporary directory, removed with this object;
  // null when none can be made (the caller goes on in core).
  static std::unique_ptr<ScratchStore> Make(const std::string& prefix);
  // The store in the folder `name` of a run's store, kept with it (a
  // resumed run reads back what was paged before); one that does not open
  // (damaged by a power loss) is made again.
  static std::unique_ptr<ScratchStore> InRun(const std::string& run_store, const std::string& name);
  ~ScratchStore();
  ScratchStore(const ScratchStore&) = delete;
  ScratchStore& operator=(const ScratchStore&) = delete;

  storage::PagedStore& paged() { return *paged_; }
  uint64_t bytes() const { return store_->bytes_used(); }
  const std::string& folder() const { return folder_; }

 private:
  static std::unique_ptr<ScratchStore> Open(const std::string& folder, bool remove);
  ScratchStore(std::string folder, std::unique_ptr<storage::PageStore> store, bool remove);

  std::string folder_;
  std::unique_ptr<storage::PageStore> store_;
  std::unique_ptr<storage::PagedStore> paged_;
  bool remove_;
};

// Removes the folders `prefix<pid>-*` in `dir` whose process `pid` is no
// longer alive; returns how many.
int RemoveStaleScratch(const std::string& dir, const std::string& prefix);

}  // namespace hrad
