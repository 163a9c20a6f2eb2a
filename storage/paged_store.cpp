#include "storage/paged_store.h"

#include "storage/io_timer.h"

namespace hrad::storage {

PagedStore::PagedStore(PageStore& store, CodecOptions options) : store_(store), options_(options) {}

Status PagedStore::BeginWrite(uint64_t expected_raw_bytes) {
  IoTimer t(stats_.io_seconds);
  // Stored bytes never exceed raw bytes plus a header per page (>= 4 KiB raw
  // a page in practice), so 1/128 more covers the headers.
  return store_.BeginWrite(expected_raw_bytes + expected_raw_bytes / 128 + 4096);
}

Status PagedStore::PutPage(PageKind kind, uint32_t id, std::span<const uint8_t> raw) {
  IoTimer t(stats_.io_seconds);
  if (raw.size() > kMaxPageRawBytes) {
    store_.Abort();
    return Status::InvalidInput(StoreLabel(store_) + ": " + PageLabel(kind, id) + ": " +
                                std::to_string(raw.size()) + " bytes, more than a page holds");
  }
  EncodePage(kind, id, raw, options_, encoded_);
  HRAD_RETURN_IF_ERROR(store_.Put(kind, id, encoded_));
  stats_.pages_written++;
  stats_.raw_bytes_written += raw.size();
  stats_.stored_bytes_written += encoded_.size();
  return Status::Ok();
}

Status PagedStore::Erase(PageKind kind, uint32_t id) {
  IoTimer t(stats_.io_seconds);
  return store_.Erase(kind, id);
}

Status PagedStore::Commit() {
  IoTimer t(stats_.io_seconds);
  return store_.Commit();
}

void PagedStore::Abort() { store_.Abort(); }

Expected<std::optional<std::vector<uint8_t>>> PagedStore::GetPage(PageKind kind, uint32_t id) const {
  IoTimer t(stats_.io_seconds);
  auto got = store_.Get(kind, id);
  if (!got.ok() || !got->has_value()) return got;
  std::vector<uint8_t> raw;
  Status s = DecodePage(kind, id, **got, raw);
  if (!s.ok()) return s.WithPrefix(StoreLabel(store_));
  stats_.pages_read++;
  stats_.stored_bytes_read += (*got)->size();
  stats_.raw_bytes_read += raw.size();
  return std::optional<std::vector<uint8_t>>(std::move(raw));
}

}  // namespace hrad::storage
