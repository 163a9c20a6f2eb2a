// Checkpoints in a page store (storage/): the Checkpointer that Solve()
// hands a solver when a run has a store, and the identity checks that
// decide whether a store may be resumed.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "hrad/solver.h"
#include "solver/checkpointer.h"
#include "storage/checkpoint.h"
#include "storage/paged_store.h"

namespace hrad {

class StoreCheckpointer final : public Checkpointer {
 public:
  // Opens (or makes) the store in `folder` and checks that it is an hrad
  // store of this format.
  static Expected<std::unique_ptr<StoreCheckpointer>> Open(const std::string& folder);
  // Over a store the caller keeps (tests: the memory and fault-injecting
  // stores); `store` must outlive the checkpointer.
  static Expected<std::unique_ptr<StoreCheckpointer>> Over(storage::PageStore& store);

  // What resuming must match, and what each checkpoint records.
  void SetIdentity(uint64_t scene_hash, uint64_t options_hash, std::string command, double max_time_share);
  // nullopt: no checkpoint yet.
  Expected<std::optional<storage::CheckpointHeader>> Header() const;
  // Refuses a checkpoint of another scene or other options (InvalidInput,
  // naming the folder), then streams the state to `load` and checks that
  // it read all of it, and its checksum.
  Status Resume(const storage::CheckpointHeader& header, const std::function<Status(ByteSource&)>& load);

  Status AfterIteration(const RunProgress& progress, uint64_t expected_bytes,
                        const std::function<Status(ByteSink&)>& write) override;
  uint64_t store_bytes() const override { return base_->bytes_used(); }
  void ReportIo(IterationReport& report) const override;
  uint64_t checkpoints() const { return checkpoints_; }
  const storage::StorageStats& stats() const { return paged_->stats(); }
  storage::PagedStore& paged() { return *paged_; }
  const std::string& folder() const { return folder_; }

 private:
  StoreCheckpointer(std::string folder, std::unique_ptr<storage::PageStore> owned, storage::PageStore& base);
  Status Commit(const RunProgress& progress, uint64_t expected_bytes, const std::function<Status(ByteSink&)>& write);

  std::string folder_;
  std::unique_ptr<storage::PageStore> owned_;  // null when the caller keeps the store
  storage::PageStore* base_;
  std::unique_ptr<storage::PagedStore> paged_;
  uint64_t scene_hash_ = 0, options_hash_ = 0;
  std::string command_;
  double max_time_share_ = 0.1;
  uint64_t checkpoints_ = 0;
  double last_commit_s_ = 0.0;  // what the last commit took
  std::chrono::steady_clock::time_point last_commit_end_{};
};

}  // namespace hrad
