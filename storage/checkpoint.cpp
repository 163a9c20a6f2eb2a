#include "storage/checkpoint.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

#include "storage/byte_io.h"
#include "storage/crc32c.h"

namespace hrad::storage {
namespace {

constexpr int kMaxRetries = 4;  // map growth doubles each time

std::vector<uint8_t> EncodeIdentity() {
  std::vector<uint8_t> out(kStoreMagic.begin(), kStoreMagic.end());
  PutLE<uint32_t>(out, kStoreFormatVersion);
  return out;
}

Status WriteIdentity(PagedStore& store) {
  const std::vector<uint8_t> identity = EncodeIdentity();
  Status s;
  for (int attempt = 0; attempt < kMaxRetries; ++attempt) {
    s = store.BeginWrite(identity.size());
    if (s.ok()) s = store.PutPage(PageKind::kMeta, kIdentityPageId, identity);
    if (s.ok()) s = store.Commit();
    if (s.code() != StatusCode::kRetry) break;
  }
  if (!s.ok()) store.Abort();
  return s;
}

// Checkpoint header page layout (doc/storage.md): fixed fields, then the
// command's length and bytes. Nothing may follow.
std::vector<uint8_t> EncodeHeader(const CheckpointHeader& h) {
  std::vector<uint8_t> out;
  out.reserve(60 + h.command.size());
  PutLE<uint32_t>(out, h.format_version);
  PutLE<uint64_t>(out, h.scene_hash);
  PutLE<uint64_t>(out, h.options_hash);
  PutLE<uint64_t>(out, static_cast<uint64_t>(h.iteration));
  PutLE<uint64_t>(out, std::bit_cast<uint64_t>(h.elapsed_s));
  PutLE<uint64_t>(out, h.stream_bytes);
  PutLE<uint64_t>(out, h.page_count);
  PutLE<uint32_t>(out, h.stream_crc);
  PutLE<uint32_t>(out, static_cast<uint32_t>(h.command.size()));
  out.insert(out.end(), h.command.begin(), h.command.end());
  return out;
}

Status DecodeHeader(std::span<const uint8_t> bytes, CheckpointHeader& h) {
  ByteReader r(bytes);
  h.format_version = r.Read<uint32_t>();
  if (!r.ok()) return Status::Corrupt("checkpoint header: " + std::to_string(bytes.size()) + " bytes, too short");
  // The version first: a newer format may lay out everything after it anew.
  if (h.format_version != kCheckpointFormatVersion) {
    return Status::Unsupported("checkpoint format version " + std::to_string(h.format_version) +
                               ", this hrad reads " + std::to_string(kCheckpointFormatVersion));
  }
  h.scene_hash = r.Read<uint64_t>();
  h.options_hash = r.Read<uint64_t>();
  h.iteration = static_cast<int64_t>(r.Read<uint64_t>());
  h.elapsed_s = std::bit_cast<double>(r.Read<uint64_t>());
  h.stream_bytes = r.Read<uint64_t>();
  h.page_count = r.Read<uint64_t>();
  h.stream_crc = r.Read<uint32_t>();
  const uint32_t command_bytes = r.Read<uint32_t>();
  if (!r.ok()) return Status::Corrupt("checkpoint header: " + std::to_string(bytes.size()) + " bytes, too short");
  if (command_bytes > kMaxCheckpointCommandBytes || command_bytes > r.remaining()) {
    return Status::Corrupt("checkpoint header: declares a " + std::to_string(command_bytes) +
                           "-byte command, " + std::to_string(r.remaining()) + " bytes present");
  }
  h.command = r.ReadString(command_bytes);
  if (r.remaining() != 0) {
    return Status::Corrupt("checkpoint header: " + std::to_string(r.remaining()) + " bytes after the command");
  }
  // Every page holds at least one byte, and ids are 32-bit.
  const bool consistent = (h.stream_bytes == 0) == (h.page_count == 0) && h.page_count <= h.stream_bytes &&
                          h.page_count <= std::numeric_limits<uint32_t>::max();
  if (!consistent) {
    return Status::Corrupt("checkpoint header: " + std::to_string(h.page_count) + " pages for a " +
                           std::to_string(h.stream_bytes) + "-byte stream");
  }
  return Status::Ok();
}

}  // namespace

Status OpenOrInitStore(PagedStore& store) {
  const std::string label = StoreLabel(store.store());
  auto got = store.GetPage(PageKind::kMeta, kIdentityPageId);
  if (!got.ok()) {
    const Status& s = got.status();
    if (s.code() == StatusCode::kCorrupt) {
      return Status::Corrupt(s.message() + " (the store's identity page: not an hrad store, or damaged)");
    }
    return s;
  }
  if (!got->has_value()) {
    for (PageKind kind : kAllPageKinds) {
      auto n = store.store().PageCount(kind);
      if (!n.ok()) return n.status();
      if (*n != 0) return Status::InvalidInput(label + ": holds pages but no identity page: not an hrad store");
    }
    return WriteIdentity(store);
  }
  const std::vector<uint8_t>& id = **got;
  ByteReader r(id);
  const std::string magic = r.ReadString(kStoreMagic.size());
  if (!r.ok() || magic != kStoreMagic) return Status::InvalidInput(label + ": not an hrad store (foreign identity page)");
  const uint32_t version = r.Read<uint32_t>();
  if (!r.ok()) return Status::Corrupt(label + ": identity page: too short");
  if (version != kStoreFormatVersion) {
    return Status::Unsupported(label + ": store format version " + std::to_string(version) + ", this hrad reads " +
                               std::to_string(kStoreFormatVersion));
  }
  if (r.remaining() != 0) return Status::Corrupt(label + ": identity page: trailing bytes");
  return Status::Ok();
}

// ---- CheckpointWriter ----

CheckpointWriter::CheckpointWriter(PagedStore& store, CheckpointHeader header, size_t page_bytes)
    : store_(store), header_(std::move(header)), page_bytes_(std::max<size_t>(page_bytes, 1)) {}

CheckpointWriter::~CheckpointWriter() { Abort(); }

Status CheckpointWriter::Fail(Status s) {
  store_.Abort();  // usually done already by the failing call; harmless twice
  state_ = State::kFailed;
  error_ = s;
  return s;
}

Status CheckpointWriter::Begin(uint64_t expected_stream_bytes) {
  if (state_ == State::kOpen) return Status::Internal(StoreLabel(store_.store()) + ": checkpoint begun twice");
  if (header_.command.size() > kMaxCheckpointCommandBytes) {
    return Status::InvalidInput(StoreLabel(store_.store()) + ": checkpoint command of " +
                                std::to_string(header_.command.size()) + " bytes, more than 1 MiB");
  }
  buffer_.clear();
  buffer_.reserve(page_bytes_);
  stream_bytes_ = 0;
  stream_crc_ = 0;
  next_page_id_ = 1;
  error_ = Status::Ok();
  Status s = store_.BeginWrite(expected_stream_bytes + header_.command.size() + 4096);
  if (!s.ok()) return Fail(s);
  state_ = State::kOpen;
  return Status::Ok();
}

Status CheckpointWriter::FlushPage() {
  if (next_page_id_ == std::numeric_limits<uint32_t>::max()) {
    return Status::InvalidInput(StoreLabel(store_.store()) + ": checkpoint stream needs more than 2^32 pages");
  }
  HRAD_RETURN_IF_ERROR(store_.PutPage(PageKind::kCheckpoint, next_page_id_, buffer_));
  ++next_page_id_;
  buffer_.clear();
  return Status::Ok();
}

Status CheckpointWriter::Append(std::span<const uint8_t> bytes) {
  if (state_ == State::kFailed) return error_;
  if (state_ != State::kOpen) return Status::Internal(StoreLabel(store_.store()) + ": Append outside a checkpoint");
  stream_crc_ = crc32c::Extend(stream_crc_, bytes);
  stream_bytes_ += bytes.size();
  while (!bytes.empty()) {
    const size_t n = std::min(bytes.size(), page_bytes_ - buffer_.size());
    buffer_.insert(buffer_.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    bytes = bytes.subspan(n);
    if (buffer_.size() == page_bytes_) {
      if (Status s = FlushPage(); !s.ok()) return Fail(s);
    }
  }
  return Status::Ok();
}

Status CheckpointWriter::EraseStalePages(uint64_t old_page_count) {
  const uint64_t n = next_page_id_ - 1;
  for (uint64_t id = n + 1; id <= old_page_count; ++id) {
    HRAD_RETURN_IF_ERROR(store_.Erase(PageKind::kCheckpoint, static_cast<uint32_t>(id)));
  }
  // Pages 1..N are all there should be; if the old header undercounted (it
  // was unreadable), find the strays.
  auto count = store_.store().PageCount(PageKind::kCheckpoint);
  if (!count.ok()) return count.status();
  if (*count == n) return Status::Ok();
  std::vector<uint32_t> stale;
  HRAD_RETURN_IF_ERROR(store_.store().ForEach(PageKind::kCheckpoint, [&](uint32_t id, std::span<const uint8_t>) {
    if (id == 0 || id > n) stale.push_back(id);
    return Status::Ok();
  }));
  for (uint32_t id : stale) HRAD_RETURN_IF_ERROR(store_.Erase(PageKind::kCheckpoint, id));
  return Status::Ok();
}

Status CheckpointWriter::Finish() {
  if (state_ == State::kFailed) return error_;
  if (state_ != State::kOpen) return Status::Internal(StoreLabel(store_.store()) + ": Finish outside a checkpoint");
  if (!buffer_.empty()) {
    if (Status s = FlushPage(); !s.ok()) return Fail(s);
  }
  // The previous checkpoint's header is still the committed one here.
  uint64_t old_page_count = 0;
  if (auto old = ReadCheckpointHeader(store_); old.ok() && old->has_value()) old_page_count = (*old)->page_count;

  header_.stream_bytes = stream_bytes_;
  header_.page_count = next_page_id_ - 1;
  header_.stream_crc = stream_crc_;
  if (Status s = store_.PutPage(PageKind::kMeta, kCheckpointHeaderPageId, EncodeHeader(header_)); !s.ok()) {
    return Fail(s);
  }
  if (Status s = EraseStalePages(old_page_count); !s.ok()) return Fail(s);
  if (Status s = store_.Commit(); !s.ok()) return Fail(s);
  state_ = State::kDone;
  return Status::Ok();
}

void CheckpointWriter::Abort() {
  if (state_ == State::kOpen) store_.Abort();
  if (state_ != State::kFailed) state_ = State::kIdle;
}

// ---- reading ----

Expected<std::optional<CheckpointHeader>> ReadCheckpointHeader(const PagedStore& store) {
  auto got = store.GetPage(PageKind::kMeta, kCheckpointHeaderPageId);
  if (!got.ok()) return got.status();
  if (!got->has_value()) return std::optional<CheckpointHeader>();
  CheckpointHeader h;
  Status s = DecodeHeader(**got, h);
  if (!s.ok()) return s.WithPrefix(StoreLabel(store.store()) + ": " + PageLabel(PageKind::kMeta, kCheckpointHeaderPageId));
  return std::optional<CheckpointHeader>(std::move(h));
}

CheckpointReader::CheckpointReader(const PagedStore& store, const CheckpointHeader& header)
    : store_(store), header_(header) {}

Status CheckpointReader::Corrupt(const std::string& what) const {
  return Status::Corrupt(StoreLabel(store_.store()) + ": checkpoint of iteration " +
                         std::to_string(header_.iteration) + ": " + what);
}

Status CheckpointReader::Fail(Status s) {
  error_ = s;
  return s;
}

Status CheckpointReader::NextPage() {
  if (next_page_id_ > header_.page_count) {
    return Corrupt("the stream ends after " + std::to_string(consumed_) + " of " +
                   std::to_string(header_.stream_bytes) + " bytes (no page " + std::to_string(next_page_id_) + ")");
  }
  auto got = store_.GetPage(PageKind::kCheckpoint, next_page_id_);
  if (!got.ok()) return got.status();
  if (!got->has_value()) return Corrupt(PageLabel(PageKind::kCheckpoint, next_page_id_) + " is missing");
  page_ = std::move(**got);
  if (page_.empty() || page_.size() > remaining()) {
    return Corrupt(PageLabel(PageKind::kCheckpoint, next_page_id_) + " holds " + std::to_string(page_.size()) +
                   " bytes, " + std::to_string(remaining()) + " remain in the stream");
  }
  page_pos_ = 0;
  ++next_page_id_;
  return Status::Ok();
}

Status CheckpointReader::Read(std::span<uint8_t> out) {
  if (!error_.ok()) return error_;
  if (out.size() > remaining()) {
    return Fail(Corrupt("reading " + std::to_string(out.size()) + " bytes with " + std::to_string(remaining()) +
                        " left in the stream"));
  }
  while (!out.empty()) {
    if (page_pos_ == page_.size()) {
      if (Status s = NextPage(); !s.ok()) return Fail(s);
    }
    const size_t n = std::min(out.size(), page_.size() - page_pos_);
    std::memcpy(out.data(), page_.data() + page_pos_, n);
    crc_ = crc32c::Extend(crc_, std::span<const uint8_t>(page_.data() + page_pos_, n));
    page_pos_ += n;
    consumed_ += n;
    out = out.subspan(n);
  }
  if (remaining() == 0) {
    if (next_page_id_ - 1 != header_.page_count) {
      return Fail(Corrupt("the stream ended at page " + std::to_string(next_page_id_ - 1) + " of " +
                          std::to_string(header_.page_count)));
    }
    if (crc_ != header_.stream_crc) return Fail(Corrupt("stream checksum mismatch"));
    page_.clear();
    page_.shrink_to_fit();
  }
  return Status::Ok();
}

Status CheckpointReader::Finish() {
  if (!error_.ok()) return error_;
  if (remaining() != 0) {
    return Fail(Corrupt(std::to_string(remaining()) + " bytes of the stream were not read"));
  }
  // A zero-length Read at the end repeats the end checks, which also covers an
  // empty stream (where no Read ever reached them).
  return Read({});
}

}  // namespace hrad::storage
