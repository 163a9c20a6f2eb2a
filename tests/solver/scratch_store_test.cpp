// Scratch stores (solver/scratch_store.h): made in the temporary directory
// under the process's id and removed with the object; the folders of a
// process that is gone (a run killed with -9) are removed by the next one,
// and those of a live process are left alone.
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "solver/scratch_store.h"

namespace hrad {
namespace {

namespace fs = std::filesystem;

TEST(ScratchStoreTest, FoldersOfDeadProcessesAreRemovedOthersKept) {
  const fs::path dir = fs::temp_directory_path() / ("hrad_scratch_store_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(0);
  ASSERT_EQ(waitpid(child, nullptr, 0), child);  // its pid is now free
  const std::string dead = "hrad-x-" + std::to_string(child) + "-abc";
  // A zombie (killed, not reaped) counts as gone.
  const pid_t zombie = fork();
  ASSERT_GE(zombie, 0);
  if (zombie == 0) _exit(0);
  for (int i = 0; i < 200 && !fs::exists("/proc/" + std::to_string(zombie) + "/stat"); ++i) usleep(1000);
  usleep(50'000);  // let it exit; it stays a zombie until waitpid below
  const std::string undead = "hrad-x-" + std::to_string(zombie) + "-ghi";
  fs::create_directories(dir / undead);
  const std::string alive = "hrad-x-" + std::to_string(getpid()) + "-def";
  for (const std::string& name : {dead, alive, std::string("hrad-x-notapid"), std::string("other-1-x")})
    fs::create_directories(dir / name / "inside");
  EXPECT_EQ(RemoveStaleScratch(dir.string(), "hrad-x-"), 2);
  EXPECT_FALSE(fs::exists(dir / dead));
  EXPECT_FALSE(fs::exists(dir / undead));
  waitpid(zombie, nullptr, 0);
  EXPECT_TRUE(fs::exists(dir / alive));
  EXPECT_TRUE(fs::exists(dir / "hrad-x-notapid"));
  EXPECT_TRUE(fs::exists(dir / "other-1-x"));
  fs::remove_all(dir);
}

TEST(ScratchStoreTest, MadeUnderThePidAndRemovedWithTheObject) {
  std::string folder;
  {
    auto store = ScratchStore::Make("hrad-scratch-test-");
    ASSERT_NE(store, nullptr);
    folder = store->folder();
    EXPECT_NE(fs::path(folder).filename().string().find("hrad-scratch-test-" + std::to_string(getpid()) + "-"),
              std::string::npos);
    EXPECT_TRUE(fs::exists(fs::path(folder) / "data.mdb"));
  }
  EXPECT_FALSE(fs::exists(folder));
}

}  // namespace
}  // namespace hrad
