#include "solver/transfer_pages.h"

#include <algorithm>
#include <cstring>


namespace hrad {

namespace {

// An entry's raw bytes: position, the two keys, the two floats, the cost
// and the flag.
constexpr size_t kEntryRawBytes = 4 + 8 + 8 + 4 + 4 + 4 + 1 + 1 + 1;

template <typename T>
void PutColumn(std::vector<uint8_t>& out, size_t& at, T v) {
  std::memcpy(out.data() + at, &v, sizeof(T));
  at += sizeof(T);
}
template <typename T>
T TakeColumn(const uint8_t*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

}  // namespace

TransferPages::TransferPages(const std::string& folder, uint64_t reserved_bytes, uint64_t max_file_bytes) {
  // Half for the page buffers (the decoded page read, the entries pending,
  // a page's raw bytes, and each file's encoded page and page read: an
  // entry's raw bytes each at most, with the codec's header and a frame's
  // overhead in the 2 KiB kept aside), half for the group with its index.
  constexpr size_t kBufferBytesPerEntry = 2 * sizeof(Entry) + 5 * kEntryRawBytes + 8;
  const size_t buffers = reserved_bytes / 2 > 2048 ? reserved_bytes / 2 - 2048 : 0;
  page_entries_ = std::clamp<size_t>(buffers / kBufferBytesPerEntry, 64, 8192);
  // An entry: the transfer, its slot in the index (at most 4 an entry: a
  // power of two at least twice the group) and the slot's record.
  group_limit_ = std::max<size_t>(16, reserved_bytes / 2 / (sizeof(PagedTransfer) + 5 * sizeof(uint32_t)));
  for (int k = 0; k < 2; ++k) {
    auto log = storage::PageLog::Create(folder + "/transfers." + std::to_string(k), max_file_bytes);
    if (!log.ok()) {
      Fail(log.status());
      return;
    }
    files_[k] = std::move(*log);
  }
  // Reserved now: grown by doubling they could pass the reserve.
  out_.reserve(page_entries_);
  page_.reserve(page_entries_);
  group_.reserve(group_limit_);
  used_slots_.reserve(group_limit_);
}

storage::StorageStats TransferPages::storage_stats() const {
  storage::StorageStats sum;
  for (const auto& f : files_) {
    if (!f) continue;
    const storage::StorageStats& s = f->stats();
    sum.pages_written += s.pages_written, sum.pages_read += s.pages_read;
    sum.raw_bytes_written += s.raw_bytes_written, sum.stored_bytes_written += s.stored_bytes_written;
    sum.raw_bytes_read += s.raw_bytes_read, sum.stored_bytes_read += s.stored_bytes_read;
    sum.io_seconds += s.io_seconds;
  }
  return sum;
}

size_t TransferPages::bytes() const {
  size_t b = group_.capacity() * sizeof(PagedTransfer) + (index_.capacity() + used_slots_.capacity()) * sizeof(uint32_t) +
             (page_.capacity() + out_.capacity()) * sizeof(Entry) + raw_.capacity();
  for (const auto& f : files_)
    if (f) b += f->buffer_bytes();
  return b;
}

uint64_t TransferPages::file_bytes() const {
  uint64_t sum = 0;
  for (const auto& f : files_)
    if (f) sum += f->bytes();
  return sum;
}

void TransferPages::Encode(const std::vector<Entry>& entries, std::vector<uint8_t>& out) {
  const uint32_t n = static_cast<uint32_t>(entries.size());
  out.resize(sizeof(uint32_t) + n * kEntryRawBytes);
  size_t at = 0;
  PutColumn(out, at, n);
  for (const Entry& e : entries) PutColumn(out, at, e.position);
  for (const Entry& e : entries) PutColumn(out, at, e.t.receiver_key);
  for (const Entry& e : entries) PutColumn(out, at, e.t.emitter_key);
  for (const Entry& e : entries) PutColumn(out, at, e.t.unoccluded);
  for (const Entry& e : entries) PutColumn(out, at, e.t.visibility);
  for (const Entry& e : entries) PutColumn(out, at, e.t.cost);
  for (const Entry& e : entries) PutColumn(out, at, e.t.must_refine);
  for (const Entry& e : entries) PutColumn(out, at, e.t.receiver_seen);
  for (const Entry& e : entries) PutColumn(out, at, e.t.emitter_seen);
}

bool TransferPages::Decode(const std::vector<uint8_t>& bytes, std::vector<Entry>& out) {
  out.clear();
  if (bytes.size() < sizeof(uint32_t)) return false;
  const uint8_t* p = bytes.data();
  const uint32_t n = TakeColumn<uint32_t>(p);
  if ((bytes.size() - sizeof(uint32_t)) % kEntryRawBytes != 0 || (bytes.size() - sizeof(uint32_t)) / kEntryRawBytes != n)
    return false;
  out.resize(n);
  for (Entry& e : out) e.position = TakeColumn<uint32_t>(p);
  for (Entry& e : out) e.t.receiver_key = TakeColumn<uint64_t>(p);
  for (Entry& e : out) e.t.emitter_key = TakeColumn<uint64_t>(p);
  for (Entry& e : out) e.t.unoccluded = TakeColumn<float>(p);
  for (Entry& e : out) e.t.visibility = TakeColumn<float>(p);
  for (Entry& e : out) e.t.cost = TakeColumn<uint32_t>(p);
  for (Entry& e : out) e.t.must_refine = TakeColumn<uint8_t>(p);
  for (Entry& e : out) e.t.receiver_seen = TakeColumn<uint8_t>(p);
  for (Entry& e : out) e.t.emitter_seen = TakeColumn<uint8_t>(p);
  return true;
}

void TransferPages::Fail(const Status& status) {
  ++stats_.failures;
  if (failure_.empty()) failure_ = status.message();
  enabled_ = false;
  group_ = {}, index_ = {}, used_slots_ = {}, page_ = {}, out_ = {};
}

void TransferPages::BeginShot() {
  if (!enabled_) return;
  // The file written last shot is read; the other is emptied and written.
  reading_ = 1 - reading_;
  files_[reading_]->Rewind();
  if (Status st = files_[1 - reading_]->Restart(); !st.ok()) return Fail(st);
  page_.clear();
  at_ = 0;
  position_ = 0;
  full_ = false;
  ClearGroup();
}

void TransferPages::ClearGroup() {
  for (uint32_t s : used_slots_) index_[s] = 0;
  used_slots_.clear();
  group_.clear();
}

bool TransferPages::ReadNextPage() {
  page_.clear();
  at_ = 0;
  auto more = files_[reading_]->Next(storage::PageKind::kLinkBranch, raw_);
  if (!more.ok()) {
    Fail(more.status());
    return false;
  }
  if (!*more) return false;
  if (!Decode(raw_, page_)) {
    Fail(Status::Corrupt(files_[reading_]->path() + ": a link branch page whose size does not match its count"));
    return false;
  }
  stats_.transfers_read += page_.size();
  NotePeak();
  return true;
}

uint64_t TransferPages::Slot(uint64_t r, uint64_t e) {
  uint64_t z = r * 0x9E3779B97F4A7C15ull ^ (e + 0xD1B54A32D192ED03ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  return z ^ (z >> 31);
}

void TransferPages::Enter(uint32_t position) {
  if (!enabled_) return;
  position_ = position;
  ClearGroup();
  // The entries of earlier positions that no walk asked for are passed
  // over; a group past its limit keeps its first entries.
  for (;;) {
    if (at_ == page_.size() && !ReadNextPage()) break;
    const Entry& e = page_[at_];
    if (e.position > position) break;
    if (e.position == position && group_.size() < group_limit_) group_.push_back(e.t);
    ++at_;
  }
  if (group_.empty()) return;
  size_t size = 16;
  while (size < 2 * group_.size()) size *= 2;
  if (index_.size() < size) index_.assign(size, 0u);
  const size_t mask = index_.size() - 1;
  for (size_t i = 0; i < group_.size(); ++i) {
    size_t s = Slot(group_[i].receiver_key, group_[i].emitter_key) & mask;
    while (index_[s] != 0) s = (s + 1) & mask;
    index_[s] = static_cast<uint32_t>(i + 1);
    used_slots_.push_back(static_cast<uint32_t>(s));
  }
  NotePeak();
}

const PagedTransfer* TransferPages::Find(uint64_t receiver_key, uint64_t emitter_key) {
  if (!enabled_) return nullptr;
  ++stats_.lookups;
  if (group_.empty()) return nullptr;
  const size_t mask = index_.size() - 1;
  for (size_t s = Slot(receiver_key, emitter_key) & mask; index_[s] != 0; s = (s + 1) & mask) {
    const PagedTransfer& t = group_[index_[s] - 1];
    if (t.receiver_key == receiver_key && t.emitter_key == emitter_key) {
      ++stats_.hits;
      return &t;
    }
  }
  return nullptr;
}

void TransferPages::Record(const PagedTransfer& t) {
  if (!enabled_ || full_ || t.cost < kMinCost) return;
  out_.push_back({position_, t});
  if (out_.size() >= page_entries_) WritePage();
}

void TransferPages::WritePage() {
  if (out_.empty()) return;
  Encode(out_, raw_);
  out_.clear();
  Status st = files_[1 - reading_]->Append(storage::PageKind::kLinkBranch, raw_);
  NotePeak();
  if (st.code() == StatusCode::kNoSpace) {
    full_ = true;
    ++stats_.full_shots;
    return;
  }
  if (!st.ok()) return Fail(st);
  ++stats_.pages_written;
}

void TransferPages::Commit() {
  if (enabled_) WritePage();
}

}  // namespace hrad
