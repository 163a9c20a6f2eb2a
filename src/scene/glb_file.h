// GlbFile: a .glb read without holding the whole file. Open() reads only the
// 12-byte header, the chunk table and the JSON chunk; the BIN chunk stays on
// disk and is read on demand through one bounded window (pread in blocks of
// `window_bytes`), so the memory a load needs is that of what it builds, not
// that of the file.
//
// Contract:
//  - Open() checks the whole container before anything is allocated from a
//    size the file states: magic, version 2, the header's length equal to the
//    file size (at most 4 GiB), every chunk 4-byte aligned and inside the file
//    (tinygltf 2.7 would accept a BIN chunk up to 8 bytes past the end), chunk
//    0 a non-empty JSON chunk, chunk 1 (if any) a non-empty BIN chunk. Errors
//    start with the path: IoError (missing, unreadable), Corrupt (bad
//    container), Unsupported (version, size).
//  - Bin(offset, len) returns a pointer to BIN-chunk bytes [offset, offset +
//    len), valid until the next call to Bin(). REQUIRES offset + len <=
//    bin_length() and len <= kMaxRead. A read that fails (the file shrank or
//    went away since Open) leaves zeros there and a sticky status(): callers
//    check status() after consuming a run of bytes.
//  - SplitForTinyGltf() turns the JSON chunk into a small GLB image for
//    tinygltf 2.7 whose BIN-chunk buffers hold 4 dummy bytes: tinygltf copies
//    every buffer without a uri out of the BIN chunk, which is the copy this
//    class exists to avoid. Buffers with a uri are left to tinygltf.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hrad/status.h"

namespace hrad {

class GlbFile {
 public:
  // The most Bin() returns in one call (larger than any accessor element).
  static constexpr size_t kMaxRead = 64;
  static constexpr size_t kMinWindow = kMaxRead;

  // `window_bytes` is raised to kMinWindow if smaller.
  static Expected<std::unique_ptr<GlbFile>> Open(const std::string& path, size_t window_bytes);
  ~GlbFile();
  GlbFile(const GlbFile&) = delete;
  GlbFile& operator=(const GlbFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& json() const { return json_; }
  bool has_bin() const { return has_bin_; }
  uint64_t bin_length() const { return bin_length_; }

  const unsigned char* Bin(uint64_t offset, size_t len);
  const Status& status() const { return status_; }
  // Window refills so far (for tests of the block logic).
  size_t refills() const { return refills_; }

  // What tinygltf gets instead of the file, and which buffers live in the BIN
  // chunk. `image` is a GLB of the rewritten JSON (each BIN buffer's
  // byteLength set to 4) and a 4-byte BIN chunk; bin_buffer_length[i] is
  // buffer i's declared byteLength if it lives in the BIN chunk, else -1.
  // `whole_file` is set instead when the JSON cannot be split safely (it does
  // not parse, or an image reads its bytes from a buffer view, which tinygltf
  // decodes from the copied buffer): then image holds the whole file, to be
  // loaded as before, and no buffer is marked.
  struct TinyGltfInput {
    std::vector<unsigned char> image;
    std::vector<int64_t> bin_buffer_length;
    bool whole_file = false;
  };
  // Errors (Corrupt, naming the buffer): a BIN buffer of byteLength 0, or
  // longer than the BIN chunk, or any BIN buffer in a file without one.
  Expected<TinyGltfInput> SplitForTinyGltf();

 private:
  GlbFile(std::string path, int fd, uint64_t size, size_t window_bytes);
  Status CheckContainer();
  Status ReadExact(uint64_t offset, size_t len, unsigned char* out);
  // Bytes [offset, offset + len) of the file through the window.
  const unsigned char* At(uint64_t offset, size_t len);

  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
  std::string json_;
  bool has_bin_ = false;
  uint64_t bin_begin_ = 0;  // file offset of the BIN chunk's data
  uint64_t bin_length_ = 0;
  std::vector<unsigned char> window_;
  uint64_t window_begin_ = 0;
  size_t window_fill_ = 0;
  size_t refills_ = 0;
  Status status_;
};

}  // namespace hrad
