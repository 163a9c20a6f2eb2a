#include "solver/transfer_pages.h"

#include <cstring>

#include "util/memory.h"

namespace hrad {

namespace {

// The page: the link's two keys, a count, then the children (the build's
// own layout, little-endian; the codec checks the bytes).
constexpr size_t kHeadBytes = 2 * sizeof(uint64_t) + sizeof(uint32_t);
constexpr size_t kEntryBytes = 2 * sizeof(uint64_t) + 2 * sizeof(float) + sizeof(uint32_t) + 1;

template <typename T>
void Put(std::vector<uint8_t>& out, T v) {
  const size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &v, sizeof(T));
}
template <typename T>
T Take(const uint8_t*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

}  // namespace

TransferPages::TransferPages(storage::PagedStore& store, uint64_t mapped_limit_bytes)
    : store_(store), mapped_limit_(mapped_limit_bytes), shared_baseline_(SharedResidentBytes()) {}

void TransferPages::BoundMappedMemory() {
  lookups_since_check_ = 0;
  const uint64_t shared = SharedResidentBytes();
  if (shared > shared_baseline_ + mapped_limit_) store_.store().ReleaseMemory();
}

uint32_t TransferPages::PageId(uint64_t r, uint64_t e) {
  uint64_t z = r * 0x9E3779B97F4A7C15ull ^ (e + 0xD1B54A32D192ED03ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return static_cast<uint32_t>(z ^ (z >> 31));
}

void TransferPages::Fail(const Status& status) {
  ++stats_.failures;
  if (failure_.empty()) failure_ = status.message();
  if (in_transaction_) store_.Abort();
  in_transaction_ = false;
  enabled_ = false;
}

bool TransferPages::Find(uint64_t parent_receiver, uint64_t parent_emitter, std::vector<PagedTransfer>& out) {
  out.clear();
  if (!enabled_) return false;
  ++stats_.lookups;
  if (++lookups_since_check_ >= kLookupsPerCheck) BoundMappedMemory();
  auto page = store_.GetPage(storage::PageKind::kLinkBranch, PageId(parent_receiver, parent_emitter));
  if (!page.ok()) {
    Fail(page.status());
    return false;
  }
  if (!*page) return false;
  const std::vector<uint8_t>& bytes = **page;
  if (bytes.size() < kHeadBytes) {
    Fail(Status::Corrupt("link branch page: too short"));
    return false;
  }
  const uint8_t* p = bytes.data();
  const uint64_t r = Take<uint64_t>(p), e = Take<uint64_t>(p);
  const uint32_t n = Take<uint32_t>(p);
  if ((bytes.size() - kHeadBytes) / kEntryBytes != n || (bytes.size() - kHeadBytes) % kEntryBytes != 0) {
    Fail(Status::Corrupt("link branch page: its size does not match its count"));
    return false;
  }
  if (r != parent_receiver || e != parent_emitter) return false;  // another link's, same hash
  out.resize(n);
  for (PagedTransfer& t : out) {
    t.receiver_key = Take<uint64_t>(p);
    t.emitter_key = Take<uint64_t>(p);
    t.unoccluded = Take<float>(p);
    t.visibility = Take<float>(p);
    t.cost = Take<uint32_t>(p);
    t.must_refine = Take<uint8_t>(p);
  }
  ++stats_.hits;
  return true;
}

void TransferPages::Write(uint64_t parent_receiver, uint64_t parent_emitter, std::span<const PagedTransfer> children) {
  if (!enabled_) return;
  if (!in_transaction_) {
    if (Status st = store_.BeginWrite(2 * kTransactionBytes); !st.ok()) return Fail(st);
    in_transaction_ = true;
  }
  raw_.clear();
  Put(raw_, parent_receiver);
  Put(raw_, parent_emitter);
  Put(raw_, static_cast<uint32_t>(children.size()));
  for (const PagedTransfer& t : children) {
    Put(raw_, t.receiver_key);
    Put(raw_, t.emitter_key);
    Put(raw_, t.unoccluded);
    Put(raw_, t.visibility);
    Put(raw_, t.cost);
    Put(raw_, t.must_refine);
  }
  Status st = store_.PutPage(storage::PageKind::kLinkBranch, PageId(parent_receiver, parent_emitter), raw_);
  if (st.code() == StatusCode::kRetry) {  // the map grew: this iteration's pages are lost, not the solve
    in_transaction_ = false;
    return;
  }
  if (!st.ok()) return Fail(st);
  ++stats_.pages_written;
  transaction_bytes_ += raw_.size();
  if (transaction_bytes_ >= kTransactionBytes) CommitTransaction();
}

void TransferPages::Commit() { CommitTransaction(); }

void TransferPages::CommitTransaction() {
  transaction_bytes_ = 0;
  if (!in_transaction_) return;
  in_transaction_ = false;
  Status st = store_.Commit();
  if (!st.ok() && st.code() != StatusCode::kRetry) return Fail(st);
  BoundMappedMemory();
}

}  // namespace hrad
