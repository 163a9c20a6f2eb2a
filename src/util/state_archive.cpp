#include "util/state_archive.h"

#include <algorithm>

namespace hrad {

void StateWriter::Put(const void* data, size_t n) {
  if (!status_.ok()) return;
  const auto* p = static_cast<const uint8_t*>(data);
  written_ += n;
  while (n > 0) {
    const size_t room = kBufferBytes - buffer_.size();
    const size_t take = std::min(room, n);
    buffer_.insert(buffer_.end(), p, p + take);
    p += take;
    n -= take;
    if (buffer_.size() == kBufferBytes && !Flush().ok()) return;
  }
}

Status StateWriter::Flush() {
  if (status_.ok() && !buffer_.empty()) status_ = sink_.Append(buffer_);
  buffer_.clear();
  return status_;
}

void StateReader::Get(void* data, size_t n) {
  if (!status_.ok()) {
    std::memset(data, 0, n);
    return;
  }
  status_ = source_.Read({static_cast<uint8_t*>(data), n});
  if (!status_.ok()) std::memset(data, 0, n);
}

bool StateReader::VectorShape(size_t element_bytes, uint64_t& size, uint64_t& capacity) {
  (*this)(size);
  (*this)(capacity);
  if (!status_.ok()) return false;
  if (capacity < size || size > source_.remaining() / element_bytes || capacity > capacity_limit_ / element_bytes) {
    Fail("a vector's size or capacity does not fit the stream");
    return false;
  }
  return true;
}

void StateReader::Tag(uint32_t tag) {
  uint32_t seen = 0;
  (*this)(seen);
  if (status_.ok() && seen != tag) Fail("section tag " + std::to_string(seen) + " where " + std::to_string(tag) + " was expected");
}

void StateReader::Fail(const std::string& why) {
  if (status_.ok()) status_ = Status::Corrupt("solver state: " + why);
}

uint64_t LayoutFingerprint(std::span<const uint64_t> sizes) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the sizes
  for (uint64_t s : sizes) {
    for (int k = 0; k < 8; ++k) {
      h ^= (s >> (8 * k)) & 0xffu;
      h *= 1099511628211ull;
    }
  }
  return h;
}

}  // namespace hrad
