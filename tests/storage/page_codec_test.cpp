#include "storage/page_codec.h"

#include <gtest/gtest.h>

#include <random>

#include "storage/crc32c.h"

namespace hrad::storage {
namespace {

std::vector<uint8_t> Compressible(size_t n) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>((i / 7) % 13 + (i % 3));
  return v;
}

std::vector<uint8_t> Random(size_t n, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> v(n);
  for (auto& b : v) b = static_cast<uint8_t>(rng());
  return v;
}

std::vector<uint8_t> Encode(std::span<const uint8_t> raw, PageKind kind = PageKind::kCheckpoint, uint32_t id = 12) {
  std::vector<uint8_t> out;
  EncodePage(kind, id, raw, CodecOptions{}, out);
  return out;
}

void Put32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}
// Rewrites the header CRC, as a hostile (not a damaged) page would.
void ResealHeader(std::vector<uint8_t>& b) { Put32(b, 24, crc32c::Value(std::span<const uint8_t>(b.data(), 24))); }

TEST(PageCodecTest, RoundTrips) {
  for (const auto& raw : {Compressible(100000), Random(100000), std::vector<uint8_t>{}, std::vector<uint8_t>{42},
                          Compressible(3 << 20), Random(3 << 20, 7)}) {
    std::vector<uint8_t> page = Encode(raw);
    std::vector<uint8_t> back{1, 2, 3};
    ASSERT_TRUE(DecodePage(PageKind::kCheckpoint, 12, page, back).ok()) << raw.size();
    EXPECT_EQ(back, raw);
  }
}

TEST(PageCodecTest, HeaderLayoutAndCodecChoice) {
  std::vector<uint8_t> page = Encode(Compressible(100000), PageKind::kChunk, 0x01020304);
  EXPECT_EQ(std::string(page.begin(), page.begin() + 4), "HRPG");
  EXPECT_EQ(page[4], 1);  // version, little-endian
  EXPECT_EQ(page[5], 0);
  EXPECT_EQ(page[6], 5);  // kChunk
  EXPECT_EQ(page[7], 1);  // zstd
  EXPECT_EQ(page[8], 4);  // id, little-endian
  EXPECT_EQ(page[11], 1);
  EXPECT_LT(page.size(), 20000u);
  // Incompressible data is stored raw: header plus the bytes.
  std::vector<uint8_t> random = Random(5000);
  std::vector<uint8_t> raw_page = Encode(random);
  EXPECT_EQ(raw_page[7], 0);
  EXPECT_EQ(raw_page.size(), kPageHeaderBytes + random.size());
  EXPECT_EQ(Encode({}).size(), kPageHeaderBytes);
}

TEST(PageCodecTest, EverySingleBitFlipIsDetected) {
  for (const auto& raw : {Compressible(300), Random(60)}) {
    const std::vector<uint8_t> page = Encode(raw);
    for (size_t bit = 0; bit < 8 * page.size(); ++bit) {
      std::vector<uint8_t> bad = page;
      bad[bit / 8] = static_cast<uint8_t>(bad[bit / 8] ^ (1u << (bit % 8)));
      std::vector<uint8_t> out;
      Status s = DecodePage(PageKind::kCheckpoint, 12, bad, out);
      ASSERT_FALSE(s.ok()) << "bit " << bit;
      EXPECT_NE(s.message().find("checkpoint page 12: "), std::string::npos) << s.message();
    }
  }
}

TEST(PageCodecTest, TruncationAtEveryLengthAndExtensionAreDetected) {
  for (const auto& raw : {Compressible(2000), Random(200)}) {
    const std::vector<uint8_t> page = Encode(raw);
    for (size_t n = 0; n < page.size(); ++n) {
      std::vector<uint8_t> out;
      Status s = DecodePage(PageKind::kCheckpoint, 12, std::span<const uint8_t>(page.data(), n), out);
      ASSERT_EQ(s.code(), StatusCode::kCorrupt) << n;
    }
    std::vector<uint8_t> longer = page;
    longer.push_back(0);
    std::vector<uint8_t> out;
    EXPECT_EQ(DecodePage(PageKind::kCheckpoint, 12, longer, out).code(), StatusCode::kCorrupt);
  }
}

TEST(PageCodecTest, WrongKindOrIdIsCorrupt) {
  const std::vector<uint8_t> page = Encode(Compressible(1000), PageKind::kCheckpoint, 12);
  std::vector<uint8_t> out;
  Status s = DecodePage(PageKind::kCheckpoint, 13, page, out);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_EQ(s.message(), "checkpoint page 13: holds checkpoint page 12 instead");
  s = DecodePage(PageKind::kElementSubtree, 12, page, out);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find("element_subtree page 12"), std::string::npos) << s.message();
}

TEST(PageCodecTest, AnotherVersionIsUnsupported) {
  std::vector<uint8_t> page = Encode(Compressible(1000));
  page[4] = 7;
  ResealHeader(page);
  std::vector<uint8_t> out;
  Status s = DecodePage(PageKind::kCheckpoint, 12, page, out);
  EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  EXPECT_EQ(s.message(), "checkpoint page 12: page format version 7, this hrad reads 1");
}

TEST(PageCodecTest, HostileRawSizeIsRefusedBeforeAllocating) {
  // A 100-byte zstd page whose (correctly sealed) header claims 2 GiB raw.
  std::vector<uint8_t> page = Encode(Compressible(100000));
  page.resize(kPageHeaderBytes + 100);
  Put32(page, 12, 0x80000000u);  // raw size
  Put32(page, 16, 100);          // payload size
  Put32(page, 20, crc32c::Value(std::span<const uint8_t>(page.data() + kPageHeaderBytes, 100)));
  ResealHeader(page);
  std::vector<uint8_t> out;
  Status s = DecodePage(PageKind::kCheckpoint, 12, page, out);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find("more than zstd can expand to"), std::string::npos) << s.message();
  EXPECT_EQ(out.capacity(), 0u);  // nothing was allocated for the output
  EXPECT_EQ(MaxRawBytesFor(100), 100u * 32768 + (1u << 20));
  EXPECT_EQ(MaxRawBytesFor(1u << 30), uint64_t{1} << 31);
}

TEST(PageCodecTest, RawSizeDisagreeingWithTheFrameIsRefused) {
  std::vector<uint8_t> page = Encode(Compressible(100000));
  Put32(page, 12, 99999);  // within the bound, but not the frame's content size
  ResealHeader(page);
  std::vector<uint8_t> out;
  EXPECT_EQ(DecodePage(PageKind::kCheckpoint, 12, page, out).code(), StatusCode::kCorrupt);
  EXPECT_EQ(out.capacity(), 0u);
  // A raw page whose raw size differs from its payload.
  std::vector<uint8_t> raw_page = Encode(Random(500));
  Put32(raw_page, 12, 501);
  ResealHeader(raw_page);
  EXPECT_EQ(DecodePage(PageKind::kCheckpoint, 12, raw_page, out).code(), StatusCode::kCorrupt);
  // An unknown codec.
  raw_page = Encode(Random(500));
  raw_page[7] = 9;
  ResealHeader(raw_page);
  EXPECT_EQ(DecodePage(PageKind::kCheckpoint, 12, raw_page, out).code(), StatusCode::kCorrupt);
}

}  // namespace
}  // namespace hrad::storage
