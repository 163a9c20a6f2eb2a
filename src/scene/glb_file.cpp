#include "scene/glb_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <utility>

#include <nlohmann/json.hpp>

namespace hrad {

namespace {

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;
constexpr uint32_t kDummyBinBytes = 4;  // tinygltf 2.7 wants a BIN chunk of at least 4 bytes

uint32_t ReadU32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}

void AppendU32(std::vector<unsigned char>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}

// A GLB of `json` (padded with spaces) and, if `with_bin`, a zeroed BIN chunk
// of kDummyBinBytes.
std::vector<unsigned char> MakeGlb(const std::string& json, bool with_bin) {
  const uint32_t json_len = static_cast<uint32_t>((json.size() + 3) / 4 * 4);
  const uint32_t total = 12 + 8 + json_len + (with_bin ? 8 + kDummyBinBytes : 0);
  std::vector<unsigned char> b;
  b.reserve(total);
  AppendU32(b, kGlbMagic);
  AppendU32(b, 2);
  AppendU32(b, total);
  AppendU32(b, json_len);
  AppendU32(b, kChunkJson);
  b.insert(b.end(), json.begin(), json.end());
  b.resize(20 + json_len, ' ');
  if (with_bin) {
    AppendU32(b, kDummyBinBytes);
    AppendU32(b, kChunkBin);
    b.resize(total, 0);
  }
  return b;
}

}  // namespace

GlbFile::GlbFile(std::string path, int fd, uint64_t size, size_t window_bytes)
    : path_(std::move(path)), fd_(fd), size_(size) {
  window_.resize(static_cast<size_t>(std::min<uint64_t>(std::max(window_bytes, kMinWindow), size_)));
}

GlbFile::~GlbFile() {
  if (fd_ >= 0) ::close(fd_);
}

Expected<std::unique_ptr<GlbFile>> GlbFile::Open(const std::string& path, size_t window_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return Status::IoError(path + ": cannot open: file does not exist");
    return Status::IoError(path + ": cannot open: " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return Status::IoError(path + ": cannot read its size: " + std::strerror(e));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    return Status::IoError(path + ": cannot open: is a directory");
  }
  const uint64_t size = st.st_size < 0 ? 0 : static_cast<uint64_t>(st.st_size);
  if (size == 0) {
    ::close(fd);
    return Status::Corrupt(path + ": file is empty");
  }
  if (size > std::numeric_limits<uint32_t>::max()) {
    ::close(fd);
    return Status::Unsupported(path + ": file is larger than 4 GiB (the limit of glTF and tinygltf)");
  }
  std::unique_ptr<GlbFile> file(new GlbFile(path, fd, size, window_bytes));
  HRAD_RETURN_IF_ERROR(file->CheckContainer());
  return file;
}

Status GlbFile::ReadExact(uint64_t offset, size_t len, unsigned char* out) {
  size_t done = 0;
  while (done < len) {
    const ssize_t n = ::pread(fd_, out + done, len - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      std::memset(out + done, 0, len - done);
      return Status::IoError(path_ + ": read failed at offset " + std::to_string(offset + done) + ": " +
                             (n < 0 ? std::strerror(errno) : "the file is shorter than when it was opened"));
    }
    done += static_cast<size_t>(n);
  }
  return Status::Ok();
}

const unsigned char* GlbFile::At(uint64_t offset, size_t len) {
  if (offset >= window_begin_ && offset + len <= window_begin_ + window_fill_)
    return window_.data() + (offset - window_begin_);
  window_begin_ = offset;
  window_fill_ = static_cast<size_t>(std::min<uint64_t>(window_.size(), size_ - offset));
  ++refills_;
  Status st = ReadExact(offset, window_fill_, window_.data());
  if (!st.ok() && status_.ok()) status_ = std::move(st);
  return window_.data();
}

const unsigned char* GlbFile::Bin(uint64_t offset, size_t len) { return At(bin_begin_ + offset, len); }

// The GLB container: header, then chunks of (length, type, data), each
// 4-byte aligned and inside the file; the first is JSON, a second, if
// present, BIN. The chunk headers are read through the window.
Status GlbFile::CheckContainer() {
  if (size_ < 12)
    return Status::Corrupt(path_ + ": truncated .glb: " + std::to_string(size_) + " bytes, less than its 12-byte header");
  unsigned char header[12];
  HRAD_RETURN_IF_ERROR(ReadExact(0, 12, header));
  if (ReadU32(&header[0]) != kGlbMagic) return Status::Corrupt(path_ + ": not a .glb file (bad magic, expected 'glTF')");
  const uint32_t version = ReadU32(&header[4]);
  if (version != 2) return Status::Unsupported(path_ + ": .glb version " + std::to_string(version) + " (only 2 is supported)");
  const uint64_t length = ReadU32(&header[8]);
  if (length > size_)
    return Status::Corrupt(path_ + ": truncated .glb: header says " + std::to_string(length) + " bytes, file has " +
                           std::to_string(size_));
  if (length < size_)
    return Status::Corrupt(path_ + ": .glb header says " + std::to_string(length) + " bytes, but the file has " +
                           std::to_string(size_) + " (trailing bytes)");
  uint64_t at = 12, json_at = 0, json_len = 0;
  for (int chunk = 0; at < length; ++chunk) {
    const std::string what = path_ + ": .glb chunk " + std::to_string(chunk) + " at offset " + std::to_string(at);
    if (at + 8 > length) return Status::Corrupt(what + ": truncated chunk header");
    const unsigned char* h = At(at, 8);
    HRAD_RETURN_IF_ERROR(status_);
    const uint64_t chunk_len = ReadU32(h);
    const uint32_t type = ReadU32(h + 4);
    if (at + 8 + chunk_len > length)
      return Status::Corrupt(what + ": chunk length " + std::to_string(chunk_len) + " extends past the end of the file (" +
                             std::to_string(length) + " bytes)");
    if (chunk_len % 4 != 0) return Status::Corrupt(what + ": chunk length " + std::to_string(chunk_len) + " is not a multiple of 4");
    if (chunk == 0 && type != kChunkJson) return Status::Corrupt(what + ": first chunk is not JSON");
    if (chunk == 0 && chunk_len == 0) return Status::Corrupt(what + ": JSON chunk is empty");
    if (chunk == 1 && type != kChunkBin) return Status::Corrupt(what + ": second chunk is not BIN");
    // tinygltf 2.7 refuses an empty BIN chunk too ("Insufficient Chunk1(BIN) data size").
    if (chunk == 1 && chunk_len == 0) return Status::Corrupt(what + ": BIN chunk is empty");
    if (chunk == 0) json_at = at + 8, json_len = chunk_len;
    if (chunk == 1) has_bin_ = true, bin_begin_ = at + 8, bin_length_ = chunk_len;
    at += 8 + chunk_len;
  }
  if (at == 12) return Status::Corrupt(path_ + ": truncated .glb: no JSON chunk");
  // The JSON chunk lies inside the file (checked above), so its length is bounded by the file's.
  json_.resize(static_cast<size_t>(json_len));
  return ReadExact(json_at, json_.size(), reinterpret_cast<unsigned char*>(json_.data()));
}

Expected<GlbFile::TinyGltfInput> GlbFile::SplitForTinyGltf() {
  using Json = nlohmann::ordered_json;
  TinyGltfInput in;
  Json j = Json::parse(json_, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    // tinygltf parses the same JSON with the same library and reports the error.
    in.image = MakeGlb(json_, has_bin_);
    return in;
  }
  auto whole_file = [&]() -> Expected<TinyGltfInput> {
    TinyGltfInput w;
    w.whole_file = true;
    w.image.resize(static_cast<size_t>(size_));
    HRAD_RETURN_IF_ERROR(ReadExact(0, w.image.size(), w.image.data()));
    return w;
  };
  // tinygltf decodes an image stored in a buffer view from the buffer it copied.
  if (auto it = j.find("images"); it != j.end() && it->is_array())
    for (const Json& image : *it)
      if (image.is_object() && image.contains("bufferView")) return whole_file();

  // Every buffer without a uri is the BIN chunk to tinygltf 2.7; a byteLength
  // that is not an unsigned integer is left for tinygltf to refuse.
  auto buffers = j.find("buffers");
  if (has_bin_ && buffers != j.end() && buffers->is_array()) {
    in.bin_buffer_length.assign(buffers->size(), -1);
    for (size_t i = 0; i < buffers->size(); ++i) {
      Json& b = (*buffers)[i];
      if (!b.is_object()) continue;
      auto uri = b.find("uri");
      if (uri != b.end() && uri->is_string() && !uri->get_ref<const std::string&>().empty()) continue;
      auto byte_length = b.find("byteLength");
      if (byte_length == b.end() || !byte_length->is_number_unsigned()) continue;
      const uint64_t declared = byte_length->get<uint64_t>();
      const std::string what = path_ + ": malformed glTF: buffer " + std::to_string(i);
      if (declared == 0) return Status::Corrupt(what + " in the BIN chunk has byteLength 0");
      if (declared > bin_length_)
        return Status::Corrupt(what + ": byteLength " + std::to_string(declared) + " exceeds the BIN chunk (" +
                               std::to_string(bin_length_) + " bytes)");
      in.bin_buffer_length[i] = static_cast<int64_t>(declared);
      *byte_length = kDummyBinBytes;
    }
  }
  std::string text;
  try {
    text = j.dump();
  } catch (const std::exception&) {
    return whole_file();  // not expected: what nlohmann parsed it can write
  }
  j = Json();
  in.image = MakeGlb(text, has_bin_);
  return in;
}

}  // namespace hrad
