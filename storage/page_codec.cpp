#include "storage/page_codec.h"

#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

#include "storage/byte_io.h"
#include "storage/crc32c.h"
#include "util/check.h"

namespace hrad::storage {
namespace {

constexpr uint8_t kMagic[4] = {'H', 'R', 'P', 'G'};
constexpr size_t kHeaderCrcOffset = 24;  // the header CRC covers bytes [0, 24)

struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxDeleter {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

// One context per thread, reused for every page: creating one costs more
// than compressing a small page.
ZSTD_CCtx* ThreadCCtx() {
  thread_local std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx(ZSTD_createCCtx());
  HRAD_CHECK(cctx != nullptr);
  return cctx.get();
}
ZSTD_DCtx* ThreadDCtx() {
  thread_local std::unique_ptr<ZSTD_DCtx, DCtxDeleter> dctx(ZSTD_createDCtx());
  HRAD_CHECK(dctx != nullptr);
  return dctx.get();
}

void WriteHeader(PageKind kind, uint32_t id, PageCodec codec, uint32_t raw_size, uint32_t payload_size,
                 uint32_t payload_crc, std::vector<uint8_t>& header) {
  header.clear();
  header.insert(header.end(), kMagic, kMagic + 4);
  PutLE<uint16_t>(header, kPageFormatVersion);
  PutLE<uint8_t>(header, static_cast<uint8_t>(kind));
  PutLE<uint8_t>(header, static_cast<uint8_t>(codec));
  PutLE<uint32_t>(header, id);
  PutLE<uint32_t>(header, raw_size);
  PutLE<uint32_t>(header, payload_size);
  PutLE<uint32_t>(header, payload_crc);
  PutLE<uint32_t>(header, crc32c::Value(header));
}

}  // namespace

uint64_t MaxRawBytesFor(uint64_t payload_bytes) {
  return std::min(kMaxPageRawBytes, payload_bytes * 32768 + (uint64_t{1} << 20));
}

void EncodePage(PageKind kind, uint32_t id, std::span<const uint8_t> raw, const CodecOptions& options,
                std::vector<uint8_t>& out) {
  HRAD_CHECK(raw.size() <= kMaxPageRawBytes);
  const size_t bound = ZSTD_compressBound(raw.size());
  out.resize(kPageHeaderBytes + bound);
  size_t payload = 0;
  PageCodec codec = PageCodec::kRaw;
  if (!raw.empty()) {
    ZSTD_CCtx* cctx = ThreadCCtx();
    ZSTD_CCtx_reset(cctx, ZSTD_reset_session_and_parameters);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, options.zstd_level);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 1);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 0);  // the page has its own CRC
    size_t n = ZSTD_compress2(cctx, out.data() + kPageHeaderBytes, bound, raw.data(), raw.size());
    // An error (which compressBound's room makes impossible) just stores raw.
    if (!ZSTD_isError(n) && n < raw.size()) {
      payload = n;
      codec = PageCodec::kZstd;
    }
  }
  if (codec == PageCodec::kRaw) {
    out.resize(kPageHeaderBytes + raw.size());
    if (!raw.empty()) std::memcpy(out.data() + kPageHeaderBytes, raw.data(), raw.size());
    payload = raw.size();
  }
  out.resize(kPageHeaderBytes + payload);
  std::span<const uint8_t> payload_bytes(out.data() + kPageHeaderBytes, payload);
  std::vector<uint8_t> header;
  header.reserve(kPageHeaderBytes);
  WriteHeader(kind, id, codec, static_cast<uint32_t>(raw.size()), static_cast<uint32_t>(payload),
              crc32c::Value(payload_bytes), header);
  std::memcpy(out.data(), header.data(), kPageHeaderBytes);
}

Status DecodePage(PageKind kind, uint32_t id, std::span<const uint8_t> bytes, std::vector<uint8_t>& raw) {
  const std::string where = PageLabel(kind, id) + ": ";
  if (bytes.size() < kPageHeaderBytes) {
    return Status::Corrupt(where + std::to_string(bytes.size()) + " bytes, shorter than a page header (" +
                           std::to_string(kPageHeaderBytes) + ")");
  }
  if (!std::equal(kMagic, kMagic + 4, bytes.begin())) return Status::Corrupt(where + "not a page (bad magic)");
  // Magic and version are the only fields every page format version keeps in
  // place, so the version is checked before a CRC whose position a newer
  // format may have moved.
  const auto version = GetLE<uint16_t>(bytes.data() + 4);
  if (version != kPageFormatVersion) {
    return Status::Unsupported(where + "page format version " + std::to_string(version) + ", this hrad reads " +
                               std::to_string(kPageFormatVersion));
  }
  // The header CRC next: every later message can then trust the fields.
  const uint32_t header_crc = GetLE<uint32_t>(bytes.data() + kHeaderCrcOffset);
  if (crc32c::Value(bytes.first(kHeaderCrcOffset)) != header_crc) {
    return Status::Corrupt(where + "header checksum mismatch");
  }
  ByteReader r(bytes.subspan(6, kHeaderCrcOffset - 6));
  const auto stored_kind = r.Read<uint8_t>();
  const auto codec = r.Read<uint8_t>();
  const auto stored_id = r.Read<uint32_t>();
  const auto raw_size = r.Read<uint32_t>();
  const auto payload_size = r.Read<uint32_t>();
  const auto payload_crc = r.Read<uint32_t>();
  if (!r.ok()) return Status::Internal(where + "header layout");
  if (stored_kind != static_cast<uint8_t>(kind) || stored_id != id) {
    return Status::Corrupt(where + "holds " + PageLabel(static_cast<PageKind>(stored_kind), stored_id) +
                           " instead");
  }
  if (payload_size != bytes.size() - kPageHeaderBytes) {
    return Status::Corrupt(where + "header declares a " + std::to_string(payload_size) + "-byte payload, " +
                           std::to_string(bytes.size() - kPageHeaderBytes) + " bytes present");
  }
  const std::span<const uint8_t> payload = bytes.subspan(kPageHeaderBytes);
  if (crc32c::Value(payload) != payload_crc) return Status::Corrupt(where + "payload checksum mismatch");

  if (codec == static_cast<uint8_t>(PageCodec::kRaw)) {
    if (raw_size != payload_size) {
      return Status::Corrupt(where + "stored raw but raw size " + std::to_string(raw_size) +
                             " differs from payload size " + std::to_string(payload_size));
    }
    raw.assign(payload.begin(), payload.end());
    return Status::Ok();
  }
  if (codec != static_cast<uint8_t>(PageCodec::kZstd)) {
    return Status::Corrupt(where + "unknown codec " + std::to_string(codec));
  }
  if (raw_size > MaxRawBytesFor(payload_size)) {
    return Status::Corrupt(where + "declares " + std::to_string(raw_size) + " raw bytes for a " +
                           std::to_string(payload_size) + "-byte zstd payload, more than zstd can expand to");
  }
  // The frame must be exactly the payload and declare the same content size.
  const size_t frame = ZSTD_findFrameCompressedSize(payload.data(), payload.size());
  if (ZSTD_isError(frame) || frame != payload.size()) {
    return Status::Corrupt(where + "zstd payload is not exactly one frame");
  }
  const unsigned long long content = ZSTD_getFrameContentSize(payload.data(), payload.size());
  if (content != raw_size) {
    return Status::Corrupt(where + "zstd frame's content size differs from the header's raw size " +
                           std::to_string(raw_size));
  }
  raw.resize(raw_size);
  const size_t n = ZSTD_decompressDCtx(ThreadDCtx(), raw.data(), raw.size(), payload.data(), payload.size());
  if (ZSTD_isError(n)) {
    raw.clear();
    return Status::Corrupt(where + "zstd: " + ZSTD_getErrorName(n));
  }
  if (n != raw_size) {
    raw.clear();
    return Status::Corrupt(where + "decompressed to " + std::to_string(n) + " bytes, header declares " +
                           std::to_string(raw_size));
  }
  return Status::Ok();
}

}  // namespace hrad::storage
