#include "util/memory_limit.h"

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

namespace hrad {
namespace {

constexpr uint64_t kMiB = 1048576;
constexpr uint64_t kNoAddressLimit = std::numeric_limits<uint64_t>::max();

// A fake /proc and /sys/fs/cgroup in a folder of the test's own.
class MemoryLimitTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() /
            ("hrad_memory_limit_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
             "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(root_);
    sources_.proc_root = (root_ / "proc").string();
    sources_.cgroup_root = (root_ / "cgroup").string();
    sources_.address_space_bytes = kNoAddressLimit;
    Write("proc/self/status", "Name:\thrad\nVmSize:\t 1048576 kB\nVmRSS:\t  102400 kB\n");
  }
  void TearDown() override { std::filesystem::remove_all(root_); }

  void Write(const std::string& path, const std::string& text) {
    const std::filesystem::path p = root_ / path;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }

  std::filesystem::path root_;
  MemoryLimitSources sources_;
};

TEST_F(MemoryLimitTest, NothingReadableIsNoLimit) {
  std::filesystem::remove_all(root_);
  const MemoryLimit limit = FindMemoryLimit(sources_);
  EXPECT_EQ(limit.bytes, 0u);
}

TEST_F(MemoryLimitTest, TheMachineIsWhatIsAvailablePlusWhatWeHold) {
  Write("proc/meminfo", "MemTotal:       24683676 kB\nMemFree:  100 kB\nMemAvailable:    2097152 kB\n");
  const MemoryLimit limit = FindMemoryLimit(sources_);
  EXPECT_EQ(limit.bytes, (2097152u + 102400u) * 1024u);
  EXPECT_EQ(limit.source, "the machine's available memory");
}

TEST_F(MemoryLimitTest, CgroupV2TakesTheTightestAncestor) {
  Write("proc/meminfo", "MemAvailable:    8388608 kB\n");
  Write("proc/self/cgroup", "0::/farm/job7\n");
  Write("cgroup/farm/job7/memory.max", "max\n");
  Write("cgroup/farm/memory.max", "1073741824\n");
  Write("cgroup/memory.max", "4294967296\n");
  MemoryLimit limit = FindMemoryLimit(sources_);
  EXPECT_EQ(limit.bytes, 1024 * kMiB);
  EXPECT_EQ(limit.source, "cgroup memory.max (/farm)");
  // memory.high throttles the group: counted as a limit too.
  Write("cgroup/farm/job7/memory.high", "536870912\n");
  limit = FindMemoryLimit(sources_);
  EXPECT_EQ(limit.bytes, 512 * kMiB);
  EXPECT_EQ(limit.source, "cgroup memory.high (/farm/job7)");
}

TEST_F(MemoryLimitTest, CgroupV1ReadsTheMemoryController) {
  Write("proc/meminfo", "MemAvailable:    8388608 kB\n");
  // Unlimited where the path points (2^63 rounded to a page), limited at
  // the mount's root, as a container sees its own group.
  Write("proc/self/cgroup", "9:name=systemd:/\n5:cpu,memory:/process_api/abc\n0::/\n");
  Write("cgroup/memory/process_api/abc/memory.limit_in_bytes", "9223372036854771712\n");
  Write("cgroup/memory/memory.limit_in_bytes", "805306368\n");
  MemoryLimit limit = FindMemoryLimit(sources_);
  EXPECT_EQ(limit.bytes, 768 * kMiB);
  EXPECT_EQ(limit.source, "cgroup memory.limit_in_bytes (/)");
  Write("cgroup/memory/process_api/abc/memory.memsw.limit_in_bytes", "314572800\n");
  limit = FindMemoryLimit(sources_);
  EXPECT_EQ(limit.bytes, 300 * kMiB);
  EXPECT_EQ(limit.source, "cgroup memory.memsw.limit_in_bytes (/process_api/abc)");
}

TEST_F(MemoryLimitTest, AddressSpaceCountsWhatIsMappedAlready) {
  Write("proc/meminfo", "MemAvailable:    8388608 kB\n");
  // 4 GiB of address space, 1 GiB mapped of which 100 MiB resident: 3 GiB
  // more can be mapped, so 3 GiB + 100 MiB resident at most.
  sources_.address_space_bytes = 4096 * kMiB;
  const MemoryLimit limit = FindMemoryLimit(sources_);
  EXPECT_EQ(limit.bytes, 3072 * kMiB + 100 * kMiB);
  EXPECT_EQ(limit.source, "the address-space limit (RLIMIT_AS)");
}

TEST_F(MemoryLimitTest, GarbageIsNoLimit) {
  Write("proc/meminfo", "MemAvailable:    lots\n");
  Write("proc/self/cgroup", "0::/a\nnonsense\n3:memory\n");
  Write("cgroup/a/memory.max", "twelve\n");
  Write("cgroup/memory.max", "");
  Write("cgroup/a/memory.high", "0\n");
  EXPECT_EQ(FindMemoryLimit(sources_).bytes, 0u);
}

TEST(MemoryLimitOfThisProcess, IsFoundAndBelowTheMachinesMemory) {
  // Linux has MemAvailable: some limit is always found, never above the
  // machine's memory.
  const MemoryLimit limit = FindMemoryLimit();
  ASSERT_GT(limit.bytes, 0u);
  EXPECT_FALSE(limit.source.empty());
  const uint64_t total = static_cast<uint64_t>(sysconf(_SC_PHYS_PAGES)) * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
  EXPECT_LE(limit.bytes, total);
}

}  // namespace
}  // namespace hrad
