#include "util/byte_size.h"

#include <gtest/gtest.h>

namespace hrad {
namespace {

TEST(ByteSizeTest, UnitsAndNumbers) {
  EXPECT_EQ(*ParseByteSize("300000"), 300000u);
  EXPECT_EQ(*ParseByteSize("512MiB"), 512ull << 20);
  EXPECT_EQ(*ParseByteSize("512M"), 512ull << 20);
  EXPECT_EQ(*ParseByteSize("2GiB"), 2ull << 30);
  EXPECT_EQ(*ParseByteSize("2gib"), 2ull << 30);
  EXPECT_EQ(*ParseByteSize("1.5GB"), 1'500'000'000u);
  EXPECT_EQ(*ParseByteSize("64KiB"), 65536u);
  EXPECT_EQ(*ParseByteSize("10kb"), 10000u);
  EXPECT_EQ(*ParseByteSize("7B"), 7u);
}

TEST(ByteSizeTest, BadSizesAreRefusedWithTheText) {
  for (const char* bad : {"", "MiB", "12XB", "-5MiB", "0", "1.2.3G", "5 MiB", "1e30"}) {
    auto r = ParseByteSize(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput) << bad;
    EXPECT_NE(r.status().message().find(std::string("'") + bad + "'"), std::string::npos) << r.status().message();
  }
}

}  // namespace
}  // namespace hrad
