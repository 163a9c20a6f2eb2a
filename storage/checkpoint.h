// Checkpoints: one committed transaction holding a header (meta page 1) and a
// byte stream cut into checkpoint pages 1..N. A new checkpoint replaces the
// previous one in the same transaction, so a kill at any moment leaves either
// the old or the new checkpoint, whole. Also the store's identity page (meta
// page 0), which says a folder is an hrad store of a format this hrad reads.
// Byte tables: doc/storage.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hrad/status.h"
#include "storage/paged_store.h"

namespace hrad::storage {

inline constexpr std::string_view kStoreMagic = "hrad store";
inline constexpr uint32_t kStoreFormatVersion = 1;
inline constexpr uint32_t kIdentityPageId = 0;          // kMeta
inline constexpr uint32_t kCheckpointHeaderPageId = 1;  // kMeta
// 2: the solvers' delivery scales (2026-12-19).
// 3: the shooting solver's radiosity textures keep their roots' gathered
//    unshot radiosity in the chunks (2026-12-24).
// 4: a standard-solver link with a cluster at an end keeps the samples its
//    rays saw where its spread was (Link::detail, 2026-12-25).
inline constexpr uint32_t kCheckpointFormatVersion = 5;
inline constexpr size_t kMaxCheckpointCommandBytes = size_t{1} << 20;

struct CheckpointHeader {
  uint32_t format_version = kCheckpointFormatVersion;
  uint64_t scene_hash = 0, options_hash = 0;
  int64_t iteration = 0;
  double elapsed_s = 0;  // solve time up to the checkpoint, so a resumed run reports the total
  std::string command;  // free text the caller uses to resume (e.g. JSON of the command line), up to 1 MiB
  uint64_t stream_bytes = 0, page_count = 0;  // filled by the writer
  uint32_t stream_crc = 0;                    // CRC32C of the whole stream, filled by the writer
};

// Checks the store's identity page (writes it into a fresh, empty store).
// Refuses, naming the folder: a store with another magic or without an
// identity page but with pages (InvalidInput: not an hrad store), another
// store format version (Unsupported), an unreadable identity page (Corrupt).
Status OpenOrInitStore(PagedStore& store);

// Streams bytes into pages; the previous checkpoint stays until Finish()
// commits. A sink: call Append any number of times. Any error aborts the
// transaction (the previous checkpoint stays) and sticks: later calls return
// it. kRetry (the store's map grew): redo the whole checkpoint, from Begin.
// REQUIRES: nothing else writes to the store meanwhile.
class CheckpointWriter {
 public:
  // page_bytes: the raw size of each page but the last (> 0).
  CheckpointWriter(PagedStore& store, CheckpointHeader header, size_t page_bytes = 1 << 20);
  ~CheckpointWriter();  // aborts an unfinished checkpoint
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  // Opens the transaction. expected_stream_bytes sizes the store's growth.
  Status Begin(uint64_t expected_stream_bytes);
  // Puts a page each time page_bytes are buffered.
  Status Append(std::span<const uint8_t> bytes);
  // The last page, the header, erases stale pages, commits.
  Status Finish();
  void Abort();

 private:
  Status Fail(Status s);
  Status FlushPage();
  Status EraseStalePages(uint64_t old_page_count);

  enum class State { kIdle, kOpen, kDone, kFailed };
  PagedStore& store_;
  CheckpointHeader header_;
  size_t page_bytes_;
  State state_ = State::kIdle;
  Status error_;
  std::vector<uint8_t> buffer_;
  uint64_t stream_bytes_ = 0;
  uint32_t stream_crc_ = 0;
  uint32_t next_page_id_ = 1;
};

// nullopt: the store holds no checkpoint. Errors: Corrupt for a header page
// that does not decode, Unsupported for a newer checkpoint format version.
Expected<std::optional<CheckpointHeader>> ReadCheckpointHeader(const PagedStore& store);

// Reads the stream back page by page (holds one page in memory). Read() fails
// with Corrupt on a missing page, a short stream, or a stream CRC mismatch
// (checked when the last byte is read); errors stick.
class CheckpointReader {
 public:
  // `store` must outlive this.
  CheckpointReader(const PagedStore& store, const CheckpointHeader& header);

  // Exactly out.size() bytes, or an error (reading past the end is Corrupt).
  Status Read(std::span<uint8_t> out);
  // Checks that every byte was read and the stream CRC matched.
  Status Finish();
  uint64_t remaining() const { return header_.stream_bytes - consumed_; }

 private:
  Status Fail(Status s);
  Status NextPage();
  Status Corrupt(const std::string& what) const;

  const PagedStore& store_;
  CheckpointHeader header_;
  Status error_;
  std::vector<uint8_t> page_;
  size_t page_pos_ = 0;
  uint32_t next_page_id_ = 1;
  uint64_t consumed_ = 0;
  uint32_t crc_ = 0;
};

}  // namespace hrad::storage
