#include "storage/crc32c.h"

#include <gtest/gtest.h>

#include <string_view>
#include <vector>

namespace hrad::storage {
namespace {

std::span<const uint8_t> Bytes(std::string_view s) { return {reinterpret_cast<const uint8_t*>(s.data()), s.size()}; }

// Bit-at-a-time CRC32C: the definition, to check the sliced tables against.
uint32_t Reference(std::span<const uint8_t> data) {
  uint32_t c = 0xFFFFFFFFu;
  for (uint8_t b : data) {
    c ^= b;
    for (int i = 0; i < 8; ++i) c = (c >> 1) ^ ((c & 1u) ? 0x82F63B78u : 0u);
  }
  return ~c;
}

TEST(Crc32cTest, StandardVectors) {
  EXPECT_EQ(crc32c::Value(Bytes("123456789")), 0xE3069283u);
  EXPECT_EQ(crc32c::Value({}), 0u);
  // RFC 3720, appendix B.4.
  std::vector<uint8_t> buf(32, 0);
  EXPECT_EQ(crc32c::Value(buf), 0x8A9136AAu);
  buf.assign(32, 0xFF);
  EXPECT_EQ(crc32c::Value(buf), 0x62A8AB43u);
  for (int i = 0; i < 32; ++i) buf[i] = static_cast<uint8_t>(i);
  EXPECT_EQ(crc32c::Value(buf), 0x46DD794Eu);
  for (int i = 0; i < 32; ++i) buf[i] = static_cast<uint8_t>(31 - i);
  EXPECT_EQ(crc32c::Value(buf), 0x113FDB5Cu);
}

TEST(Crc32cTest, MatchesBitwiseDefinitionAtEveryLengthAndOffset) {
  std::vector<uint8_t> data(300);
  uint32_t x = 12345;
  for (auto& b : data) {
    x = x * 1664525u + 1013904223u;
    b = static_cast<uint8_t>(x >> 24);
  }
  for (size_t off = 0; off < 9; ++off) {
    for (size_t len = 0; off + len <= data.size(); len += 7) {
      std::span<const uint8_t> s(data.data() + off, len);
      ASSERT_EQ(crc32c::Value(s), Reference(s)) << off << " " << len;
    }
  }
}

TEST(Crc32cTest, ExtendComposes) {
  std::string_view text = "hello, hierarchical radiosity world";
  for (size_t cut = 0; cut <= text.size(); ++cut) {
    EXPECT_EQ(crc32c::Extend(crc32c::Value(Bytes(text.substr(0, cut))), Bytes(text.substr(cut))),
              crc32c::Value(Bytes(text)));
  }
}

}  // namespace
}  // namespace hrad::storage
