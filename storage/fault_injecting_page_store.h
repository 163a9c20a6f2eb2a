// FaultInjectingPageStore: wraps a PageStore and makes chosen calls fail, the
// way leveldb's fault-injection Env does, so tests can check what a failing
// disk leaves. Failures keep the PageStore contract: a failing Put or Commit
// aborts the base transaction, so the base keeps its last commit.
#pragma once

#include <cstdint>

#include "storage/page_store.h"

namespace hrad::storage {

// Counters are 0-based and count over the wrapper's life (set_plan does not
// reset them). -1 disables a fault.
struct FaultPlan {
  int64_t fail_put_at = -1;                       // the Nth Put fails ...
  StatusCode put_failure = StatusCode::kIoError;  // ... with this code (kIoError, kNoSpace, kRetry for "map full")
  // A Put that would bring the bytes Put in total above this fails with
  // kNoSpace, and from then on every Put and Commit does.
  int64_t disk_full_after_bytes = -1;
  int64_t fail_commit_at = -1;       // the Nth Commit fails (the transaction is aborted underneath)
  int64_t flip_bit_on_get_at = -1;   // the Nth Get returns its bytes with one bit flipped ...
  uint64_t flip_bit_index = 0;       // ... bit flip_bit_index % (8 * size)
  int64_t truncate_on_get_at = -1;   // the Nth Get returns only the first half of its bytes
};

class FaultInjectingPageStore final : public PageStore {
 public:
  // `base` must outlive the wrapper.
  FaultInjectingPageStore(PageStore& base, FaultPlan plan);

  Status BeginWrite(uint64_t expected_bytes) override;
  Status Put(PageKind kind, uint32_t id, std::span<const uint8_t> bytes) override;
  Status Erase(PageKind kind, uint32_t id) override;
  Status Commit() override;
  void Abort() override;
  Expected<std::optional<std::vector<uint8_t>>> Get(PageKind kind, uint32_t id) const override;
  Status ForEach(PageKind kind,
                 const std::function<Status(uint32_t id, std::span<const uint8_t> bytes)>& fn) const override;
  Expected<uint64_t> PageCount(PageKind kind) const override;
  uint64_t bytes_used() const override { return base_.bytes_used(); }
  std::string name() const override { return base_.name(); }
  void ReleaseMemory() override { base_.ReleaseMemory(); }

  // Replaces the plan (and clears a tripped disk-full state); counters go on.
  void set_plan(FaultPlan plan);
  int64_t puts() const { return puts_; }
  int64_t gets() const { return gets_; }
  int64_t commits() const { return commits_; }
  int64_t bytes_put() const { return bytes_put_; }

 private:
  Status Fail(StatusCode code, const std::string& what);

  PageStore& base_;
  FaultPlan plan_;
  int64_t puts_ = 0;
  mutable int64_t gets_ = 0;
  int64_t commits_ = 0;
  int64_t bytes_put_ = 0;
  bool disk_full_ = false;
};

}  // namespace hrad::storage
