// A fast 64-bit hash of bytes for identities (a checkpoint's scene and
// options), not for security: equal inputs give equal values on every
// platform; a chance collision of different inputs is about 2^-64.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <type_traits>

namespace hrad {

class Hash64 {
 public:
  void Add(std::span<const uint8_t> bytes) {
    size_t i = 0;
    for (; i + 8 <= bytes.size(); i += 8) {
      uint64_t w;
      std::memcpy(&w, bytes.data() + i, 8);
      Mix(w);
    }
    uint64_t tail = 0;
    for (size_t k = 0; i + k < bytes.size(); ++k) tail |= uint64_t{bytes[i + k]} << (8 * k);
    Mix(tail ^ (uint64_t{bytes.size()} << 56));
  }
  template <typename T>
  void AddValue(const T& value) {
    static_assert(std::is_trivially_copyable_v<T> && std::has_unique_object_representations_v<T>);
    Add({reinterpret_cast<const uint8_t*>(&value), sizeof(T)});
  }
  void AddFloat(float f) { uint32_t u; std::memcpy(&u, &f, 4); AddValue(u); }
  void AddDouble(double d) { uint64_t u; std::memcpy(&u, &d, 8); AddValue(u); }
  void AddString(std::string_view s) {
    Add({reinterpret_cast<const uint8_t*>(s.data()), s.size()});
  }
  uint64_t value() const {
    uint64_t z = h_;  // splitmix64's finaliser
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  void Mix(uint64_t w) {
    h_ = (h_ ^ w) * 0x9E3779B97F4A7C15ull;
    h_ ^= h_ >> 29;
  }
  uint64_t h_ = 0x243F6A8885A308D3ull;
};

}  // namespace hrad
