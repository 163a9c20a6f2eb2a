// PageLog (storage/page_log.h): pages come back in the order written, decoded
// and verified; a damaged, truncated or foreign-kind page is refused with
// the file named; a full log refuses the page past its limit and keeps the
// ones before; Restart empties it.
#include "storage/page_log.h"

#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "temp_dir.h"

namespace hrad::storage {
namespace {

std::vector<uint8_t> Bytes(size_t n, uint8_t seed) {
  std::vector<uint8_t> b(n);
  for (size_t i = 0; i < n; ++i) b[i] = static_cast<uint8_t>((i / 7) * seed);
  return b;
}

TEST(PageLogTest, PagesComeBackInTheirOrder) {
  testing::TempDir dir;
  auto log = PageLog::Create(dir.sub("log"));
  ASSERT_TRUE(log.ok()) << log.status().message();
  PageLog& l = **log;
  const std::vector<std::vector<uint8_t>> pages = {Bytes(5000, 3), Bytes(0, 1), Bytes(70000, 11)};
  for (const auto& p : pages) ASSERT_TRUE(l.Append(PageKind::kLinkBranch, p).ok());
  EXPECT_EQ(l.pages(), 3u);
  EXPECT_LT(l.bytes(), 75000u);  // compressed
  std::vector<uint8_t> raw;
  for (int round = 0; round < 2; ++round) {
    l.Rewind();
    for (const auto& p : pages) {
      auto more = l.Next(PageKind::kLinkBranch, raw);
      ASSERT_TRUE(more.ok()) << more.status().message();
      ASSERT_TRUE(*more);
      EXPECT_EQ(raw, p);
    }
    auto end = l.Next(PageKind::kLinkBranch, raw);
    ASSERT_TRUE(end.ok());
    EXPECT_FALSE(*end);
  }
  EXPECT_EQ(l.stats().pages_written, 3u);
  EXPECT_EQ(l.stats().pages_read, 6u);
  ASSERT_TRUE(l.Restart().ok());
  EXPECT_EQ(l.pages(), 0u);
  EXPECT_EQ(std::filesystem::file_size(dir.sub("log")), 0u);
  auto none = l.Next(PageKind::kLinkBranch, raw);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(*none);
}

TEST(PageLogTest, ADamagedTruncatedOrForeignPageIsRefused) {
  testing::TempDir dir;
  const std::string path = dir.sub("log");
  auto log = PageLog::Create(path);
  ASSERT_TRUE(log.ok());
  PageLog& l = **log;
  ASSERT_TRUE(l.Append(PageKind::kLinkBranch, Bytes(3000, 5)).ok());
  ASSERT_TRUE(l.Append(PageKind::kLinkBranch, Bytes(3000, 9)).ok());
  std::vector<uint8_t> raw;
  l.Rewind();
  auto foreign = l.Next(PageKind::kChunk, raw);  // another kind's page at this place
  ASSERT_FALSE(foreign.ok());
  EXPECT_NE(foreign.status().message().find(path), std::string::npos) << foreign.status().message();

  // One bit flipped in the first page's payload.
  const uint64_t size = std::filesystem::file_size(path);
  {
    std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(40);
    io.put('\x5a');
  }
  l.Rewind();
  auto damaged = l.Next(PageKind::kLinkBranch, raw);
  ASSERT_FALSE(damaged.ok());
  EXPECT_EQ(damaged.status().code(), StatusCode::kCorrupt);
  EXPECT_NE(damaged.status().message().find(path), std::string::npos) << damaged.status().message();

  // The file cut short in the second page.
  std::filesystem::resize_file(path, size - 10);
  auto cut = PageLog::Create(dir.sub("other"));  // a log that wrote both, then lost its tail
  ASSERT_TRUE(cut.ok());
  ASSERT_TRUE((*cut)->Append(PageKind::kLinkBranch, Bytes(3000, 5)).ok());
  ASSERT_TRUE((*cut)->Append(PageKind::kLinkBranch, Bytes(3000, 9)).ok());
  std::filesystem::resize_file(dir.sub("other"), std::filesystem::file_size(dir.sub("other")) - 10);
  (*cut)->Rewind();
  auto first = (*cut)->Next(PageKind::kLinkBranch, raw);
  ASSERT_TRUE(first.ok() && *first);
  auto second = (*cut)->Next(PageKind::kLinkBranch, raw);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.status().message().find("truncated"), std::string::npos) << second.status().message();
}

TEST(PageLogTest, AFullLogRefusesThePagePastItsLimitAndKeepsTheOthers) {
  testing::TempDir dir;
  auto log = PageLog::Create(dir.sub("log"), 4096);
  ASSERT_TRUE(log.ok());
  PageLog& l = **log;
  ASSERT_TRUE(l.Append(PageKind::kLinkBranch, Bytes(2000, 7)).ok());
  Status st = Status::Ok();
  int written = 1;
  for (; written < 100 && st.ok(); ++written) st = l.Append(PageKind::kLinkBranch, Bytes(2000, static_cast<uint8_t>(written)));
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.code(), StatusCode::kNoSpace);
  EXPECT_LE(l.bytes(), 4096u);
  std::vector<uint8_t> raw;
  l.Rewind();
  uint32_t read = 0;
  for (;;) {
    auto more = l.Next(PageKind::kLinkBranch, raw);
    ASSERT_TRUE(more.ok()) << more.status().message();
    if (!*more) break;
    ++read;
  }
  EXPECT_EQ(read, l.pages());
  EXPECT_GE(read, 1u);
}

TEST(PageLogTest, AFolderThatDoesNotExistIsAnErrorNamingThePath) {
  testing::TempDir dir;
  auto log = PageLog::Create(dir.sub("missing/log"));
  ASSERT_FALSE(log.ok());
  EXPECT_NE(log.status().message().find("missing/log"), std::string::npos);
}

}  // namespace
}  // namespace hrad::storage
