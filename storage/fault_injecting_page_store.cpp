#include "storage/fault_injecting_page_store.h"

namespace hrad::storage {
namespace {

Status MakeStatus(StatusCode code, std::string msg) {
  switch (code) {
    case StatusCode::kOk:
    case StatusCode::kIoError: return Status::IoError(std::move(msg));
    case StatusCode::kInvalidInput: return Status::InvalidInput(std::move(msg));
    case StatusCode::kCorrupt: return Status::Corrupt(std::move(msg));
    case StatusCode::kUnsupported: return Status::Unsupported(std::move(msg));
    case StatusCode::kNoSpace: return Status::NoSpace(std::move(msg));
    case StatusCode::kRetry: return Status::Retry(std::move(msg));
    case StatusCode::kInternal: return Status::Internal(std::move(msg));
  }
  return Status::Internal(std::move(msg));
}

}  // namespace

FaultInjectingPageStore::FaultInjectingPageStore(PageStore& base, FaultPlan plan) : base_(base), plan_(plan) {}

void FaultInjectingPageStore::set_plan(FaultPlan plan) {
  plan_ = plan;
  disk_full_ = false;
}

Status FaultInjectingPageStore::Fail(StatusCode code, const std::string& what) {
  base_.Abort();  // the contract: a failing write leaves the last commit
  return MakeStatus(code, StoreLabel(base_) + ": " + what + " (injected fault)");
}

Status FaultInjectingPageStore::BeginWrite(uint64_t expected_bytes) { return base_.BeginWrite(expected_bytes); }

Status FaultInjectingPageStore::Put(PageKind kind, uint32_t id, std::span<const uint8_t> bytes) {
  const int64_t n = puts_++;
  if (n == plan_.fail_put_at) return Fail(plan_.put_failure, "writing " + PageLabel(kind, id) + " failed");
  if (plan_.disk_full_after_bytes >= 0 &&
      (disk_full_ || bytes_put_ + static_cast<int64_t>(bytes.size()) > plan_.disk_full_after_bytes)) {
    disk_full_ = true;
    return Fail(StatusCode::kNoSpace, "writing " + PageLabel(kind, id) + ": no space left on the device");
  }
  HRAD_RETURN_IF_ERROR(base_.Put(kind, id, bytes));
  bytes_put_ += static_cast<int64_t>(bytes.size());
  return Status::Ok();
}

Status FaultInjectingPageStore::Erase(PageKind kind, uint32_t id) { return base_.Erase(kind, id); }

Status FaultInjectingPageStore::Commit() {
  const int64_t n = commits_++;
  if (n == plan_.fail_commit_at) return Fail(StatusCode::kIoError, "committing failed");
  if (disk_full_) return Fail(StatusCode::kNoSpace, "committing: no space left on the device");
  return base_.Commit();
}

void FaultInjectingPageStore::Abort() { base_.Abort(); }

Expected<std::optional<std::vector<uint8_t>>> FaultInjectingPageStore::Get(PageKind kind, uint32_t id) const {
  const int64_t n = gets_++;
  auto got = base_.Get(kind, id);
  if (!got.ok() || !got->has_value()) return got;
  std::vector<uint8_t>& bytes = **got;
  if (n == plan_.flip_bit_on_get_at && !bytes.empty()) {
    const uint64_t bit = plan_.flip_bit_index % (8 * uint64_t{bytes.size()});
    bytes[bit / 8] = static_cast<uint8_t>(bytes[bit / 8] ^ (1u << (bit % 8)));
  }
  if (n == plan_.truncate_on_get_at) bytes.resize(bytes.size() / 2);
  return got;
}

Status FaultInjectingPageStore::ForEach(
    PageKind kind, const std::function<Status(uint32_t id, std::span<const uint8_t> bytes)>& fn) const {
  return base_.ForEach(kind, fn);
}

Expected<uint64_t> FaultInjectingPageStore::PageCount(PageKind kind) const { return base_.PageCount(kind); }

}  // namespace hrad::storage
