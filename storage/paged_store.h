// PagedStore: what the solver uses. A PageStore plus the page codec plus I/O
// statistics: pages go in raw and come back decoded and verified.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "hrad/status.h"
#include "storage/page_codec.h"
#include "storage/page_store.h"

namespace hrad::storage {

struct StorageStats {
  uint64_t pages_written = 0, pages_read = 0;
  uint64_t raw_bytes_written = 0, stored_bytes_written = 0;
  uint64_t raw_bytes_read = 0, stored_bytes_read = 0;
  double io_seconds = 0;  // time in store calls plus codec
};

// Same transaction contract as PageStore (any write error aborts; kRetry:
// redo the whole transaction). Not thread-safe, like PageStore.
class PagedStore {
 public:
  // `store` must outlive this.
  explicit PagedStore(PageStore& store, CodecOptions options = {});

  // expected_raw_bytes: about how many raw bytes the transaction will put.
  Status BeginWrite(uint64_t expected_raw_bytes);
  // Encodes raw (at most kMaxPageRawBytes) and puts it.
  Status PutPage(PageKind kind, uint32_t id, std::span<const uint8_t> raw);
  Status Erase(PageKind kind, uint32_t id);
  Status Commit();
  void Abort();

  // nullopt: no such page. Decoded and verified; errors start with the store
  // ("store /x/y: checkpoint page 12: payload checksum mismatch").
  Expected<std::optional<std::vector<uint8_t>>> GetPage(PageKind kind, uint32_t id) const;

  const StorageStats& stats() const { return stats_; }
  PageStore& store() { return store_; }
  const PageStore& store() const { return store_; }

 private:
  PageStore& store_;
  CodecOptions options_;
  mutable StorageStats stats_;
  std::vector<uint8_t> encoded_;  // reused between PutPage calls
};

}  // namespace hrad::storage
