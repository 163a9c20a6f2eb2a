// Little-endian field writers and a bounds-checked reader, for every format in
// storage/ (page header, identity page, checkpoint header). Fields are written
// byte by byte: no struct memcpy, no alignment or host-order assumptions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hrad::storage {

template <typename T>
void PutLE(std::vector<uint8_t>& out, T value) {
  static_assert(std::is_unsigned_v<T>);
  for (size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<uint8_t>(value >> (8 * i)));
}

template <typename T>
T GetLE(const uint8_t* p) {
  static_assert(std::is_unsigned_v<T>);
  T v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v = static_cast<T>(v | static_cast<T>(T{p[i]} << (8 * i)));
  return v;
}

// Reads fields in order; every read checks the bytes left first, and a failed
// read leaves the reader failed (ok() false) so a caller checks once at the end.
class ByteReader {
 public:
  explicit ByteReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}

  template <typename T>
  T Read() {
    if (!Has(sizeof(T))) return T{0};
    T v = GetLE<T>(bytes_.data() + pos_);
    pos_ += sizeof(T);
    return v;
  }
  // n bytes as text; empty (and failed) when fewer than n are left.
  std::string ReadString(uint64_t n) {
    if (!Has(n)) return {};
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return s;
  }
  bool ok() const { return ok_; }
  size_t remaining() const { return bytes_.size() - pos_; }

 private:
  bool Has(uint64_t n) {
    if (!ok_ || n > bytes_.size() - pos_) {
      ok_ = false;
      return false;
    }
    return true;
  }
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
  bool ok_ = true;
};

inline std::span<const uint8_t> AsBytes(std::string_view s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

}  // namespace hrad::storage
