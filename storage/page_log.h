// PageLog: a file of pages written front to back and read back front to
// back, for data that is a stream by nature (the shooting solver's log of a
// shot's transfers, solver/transfer_pages.h). Every page carries the page
// codec's header (format version, kind, id, both checksums; zstd payload),
// so a read trusts nothing; the ids are the pages' places in the file.
//
// Unlike the LMDB store there is no map: a page read or written passes
// through a buffer of the process and the system's file cache, never the
// process's resident memory; nothing survives Restart().
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hrad/status.h"
#include "storage/page_codec.h"
#include "storage/paged_store.h"

namespace hrad::storage {

class PageLog {
 public:
  // Creates (or empties) the file at `path`. max_bytes: the most the file
  // may hold; a page past it is refused as a full disk would refuse it
  // (0: no limit but the disk's).
  static Expected<std::unique_ptr<PageLog>> Create(const std::string& path, uint64_t max_bytes = 0,
                                                   CodecOptions options = {});
  ~PageLog();  // closes the file; the caller's folder removes it
  PageLog(const PageLog&) = delete;
  PageLog& operator=(const PageLog&) = delete;

  // Empties the file: the next page appended is page 0.
  Status Restart();
  // Encodes raw as page pages() of `kind` and writes it at the end.
  // kNoSpace where the disk or max_bytes is full (the pages before stay
  // readable).
  Status Append(PageKind kind, std::span<const uint8_t> raw);
  uint32_t pages() const { return pages_; }

  // Reading from the front again: Next() returns page 0, then 1, ...
  void Rewind() { read_offset_ = 0, read_next_ = 0; }
  // The next page, decoded and verified against `kind` and its place;
  // false once every page written was read. Errors: Corrupt naming the
  // file and the page, IoError.
  Expected<bool> Next(PageKind kind, std::vector<uint8_t>& raw);

  const StorageStats& stats() const { return stats_; }
  // Its buffers' bytes (a page encoded, a page read).
  size_t buffer_bytes() const { return encoded_.capacity() + read_buffer_.capacity(); }
  uint64_t bytes() const { return write_offset_; }
  const std::string& path() const { return path_; }

 private:
  PageLog(std::string path, int fd, uint64_t max_bytes, CodecOptions options);

  std::string path_;
  int fd_ = -1;
  uint64_t max_bytes_ = 0;
  CodecOptions options_;
  uint64_t write_offset_ = 0, read_offset_ = 0;
  uint32_t pages_ = 0, read_next_ = 0;
  std::vector<uint8_t> encoded_, read_buffer_;
  StorageStats stats_;
};

}  // namespace hrad::storage
