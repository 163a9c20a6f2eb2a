// The page codec: the bytes every page has in a store. A 28-byte header
// (magic, version, kind, codec, id, sizes, two CRC32Cs) then the payload, raw
// or one zstd frame. The byte table is in doc/storage.md. Decoding trusts
// nothing: every field is checked against the bytes present before use.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "hrad/status.h"
#include "storage/page_store.h"

namespace hrad::storage {

inline constexpr uint16_t kPageFormatVersion = 1;
inline constexpr size_t kPageHeaderBytes = 28;
inline constexpr uint64_t kMaxPageRawBytes = uint64_t{1} << 31;

enum class PageCodec : uint8_t { kRaw = 0, kZstd = 1 };

struct CodecOptions {
  // -1: on hall checkpoint pages a checkpoint write (compress + write at
  // ~1 GB/s) is 22-39% faster than at level 1 for 10-14% more bytes, and
  // decompression is 2x faster; levels >= 2 are slower still and barely
  // smaller.
  // Figures and reasons: doc/storage.md, "Compression level".
  int zstd_level = -1;
};

struct CodecStats {
  uint64_t pages = 0, raw_bytes = 0, stored_bytes = 0;
  double seconds = 0;
};

// Encodes raw as a page into out (replacing its contents; out's capacity is
// reused). Stores the payload raw when zstd does not shrink it.
// REQUIRES: raw.size() <= kMaxPageRawBytes.
void EncodePage(PageKind kind, uint32_t id, std::span<const uint8_t> raw, const CodecOptions& options,
                std::vector<uint8_t>& out);

// Checks everything (magic, version, kind, id, sizes, both checksums, the
// decompressed size) before returning data in raw. Errors: Status::Corrupt
// naming the page ("checkpoint page 12: payload checksum mismatch"); another
// format version: Status::Unsupported. Never allocates more than the raw size
// the (checked) header declares, and refuses a declared raw size above
// MaxRawBytesFor(payload size) before allocating.
Status DecodePage(PageKind kind, uint32_t id, std::span<const uint8_t> bytes, std::vector<uint8_t>& raw);

// The largest raw size a payload of `payload_bytes` can honestly decode to:
// min(2^31, 32768 * payload_bytes + 1 MiB). zstd's densest block is an RLE
// block, 4 bytes (3 header + 1) for 128 KiB, so no frame expands by more
// than 32768; a header claiming more is refused as corrupt.
uint64_t MaxRawBytesFor(uint64_t payload_bytes);

}  // namespace hrad::storage
