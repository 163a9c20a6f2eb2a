#include "storage/page_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "storage/io_timer.h"

namespace hrad::storage {

namespace {

// Each page is its encoded length (4 bytes, little-endian as the build
// writes it) then the encoded page.
constexpr size_t kLengthBytes = sizeof(uint32_t);

Status WriteAll(int fd, const uint8_t* data, size_t size, uint64_t offset, const std::string& path) {
  while (size > 0) {
    const ssize_t n = ::pwrite(fd, data, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == ENOSPC || errno == EDQUOT)) return Status::NoSpace(path + ": no space left on the disk");
    if (n <= 0) return Status::IoError(path + ": write failed: " + std::strerror(errno));
    data += n, size -= static_cast<size_t>(n), offset += static_cast<uint64_t>(n);
  }
  return Status::Ok();
}

// Whether all `size` bytes at offset were read (false: the file ends first).
Expected<bool> ReadAll(int fd, uint8_t* data, size_t size, uint64_t offset, const std::string& path) {
  while (size > 0) {
    const ssize_t n = ::pread(fd, data, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status::IoError(path + ": read failed: " + std::strerror(errno));
    if (n == 0) return false;
    data += n, size -= static_cast<size_t>(n), offset += static_cast<uint64_t>(n);
  }
  return true;
}

}  // namespace

Expected<std::unique_ptr<PageLog>> PageLog::Create(const std::string& path, uint64_t max_bytes, CodecOptions options) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Status::IoError(path + ": cannot create: " + std::strerror(errno));
  return std::unique_ptr<PageLog>(new PageLog(path, fd, max_bytes, options));
}

PageLog::PageLog(std::string path, int fd, uint64_t max_bytes, CodecOptions options)
    : path_(std::move(path)), fd_(fd), max_bytes_(max_bytes), options_(options) {}

PageLog::~PageLog() {
  if (fd_ >= 0) ::close(fd_);
}

Status PageLog::Restart() {
  IoTimer t(stats_.io_seconds);
  if (::ftruncate(fd_, 0) != 0) return Status::IoError(path_ + ": cannot empty: " + std::strerror(errno));
  write_offset_ = 0, pages_ = 0;
  Rewind();
  return Status::Ok();
}

Status PageLog::Append(PageKind kind, std::span<const uint8_t> raw) {
  IoTimer t(stats_.io_seconds);
  if (raw.size() > kMaxPageRawBytes) return Status::InvalidInput(path_ + ": a page of " + std::to_string(raw.size()) + " bytes");
  EncodePage(kind, pages_, raw, options_, encoded_);
  const uint32_t length = static_cast<uint32_t>(encoded_.size());
  if (max_bytes_ > 0 && write_offset_ + kLengthBytes + length > max_bytes_)
    return Status::NoSpace(path_ + ": no space left: the log's limit of " + std::to_string(max_bytes_) + " bytes");
  HRAD_RETURN_IF_ERROR(WriteAll(fd_, reinterpret_cast<const uint8_t*>(&length), kLengthBytes, write_offset_, path_));
  HRAD_RETURN_IF_ERROR(WriteAll(fd_, encoded_.data(), length, write_offset_ + kLengthBytes, path_));
  write_offset_ += kLengthBytes + length;
  ++pages_;
  stats_.pages_written++;
  stats_.raw_bytes_written += raw.size();
  stats_.stored_bytes_written += length;
  return Status::Ok();
}

Expected<bool> PageLog::Next(PageKind kind, std::vector<uint8_t>& raw) {
  IoTimer t(stats_.io_seconds);
  if (read_next_ >= pages_) return false;
  const std::string label = path_ + ": " + PageKindName(kind) + " page " + std::to_string(read_next_);
  uint32_t length = 0;
  auto got = ReadAll(fd_, reinterpret_cast<uint8_t*>(&length), kLengthBytes, read_offset_, path_);
  if (!got.ok()) return got.status();
  if (!*got || length < kPageHeaderBytes || read_offset_ + kLengthBytes + length > write_offset_)
    return Status::Corrupt(label + ": truncated");
  read_buffer_.resize(length);
  got = ReadAll(fd_, read_buffer_.data(), length, read_offset_ + kLengthBytes, path_);
  if (!got.ok()) return got.status();
  if (!*got) return Status::Corrupt(label + ": truncated");
  Status s = DecodePage(kind, read_next_, read_buffer_, raw);
  if (!s.ok()) return s.WithPrefix(path_);
  read_offset_ += kLengthBytes + length;
  ++read_next_;
  stats_.pages_read++;
  stats_.stored_bytes_read += length;
  stats_.raw_bytes_read += raw.size();
  return true;
}

}  // namespace hrad::storage
