#include "storage/lmdb_page_store.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "temp_dir.h"

namespace hrad::storage {
namespace {

using Bytes = std::vector<uint8_t>;

std::unique_ptr<PageStore> OpenOrDie(const std::string& folder, const LmdbOptions& o = {}) {
  auto s = OpenLmdbPageStore(folder, o);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(*s) : nullptr;
}

Bytes Pattern(size_t n, uint32_t seed) {
  Bytes b(n);
  uint32_t x = seed;
  for (auto& v : b) {
    x = x * 1664525u + 1013904223u;
    v = static_cast<uint8_t>(x >> 24);
  }
  return b;
}

// Puts `pages` pages of `bytes` each (ids 1..) in one transaction, announcing
// `expected` bytes; returns the first error.
Status WriteAll(PageStore& store, int pages, size_t bytes, uint64_t expected) {
  HRAD_RETURN_IF_ERROR(store.BeginWrite(expected));
  for (int i = 1; i <= pages; ++i) {
    HRAD_RETURN_IF_ERROR(store.Put(PageKind::kChunk, static_cast<uint32_t>(i), Pattern(bytes, static_cast<uint32_t>(i))));
  }
  return store.Commit();
}

TEST(LmdbPageStoreTest, DataPersistsAcrossReopen) {
  testing::TempDir dir;
  const std::string folder = dir.sub("s");
  {
    auto store = OpenOrDie(folder);
    ASSERT_TRUE(WriteAll(*store, 3, 100000, 300000).ok());
    EXPECT_EQ(store->name(), folder);
  }
  auto store = OpenOrDie(folder, LmdbOptions{.create = false});
  ASSERT_NE(store, nullptr);
  auto got = store->Get(PageKind::kChunk, 2);
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_EQ(**got, Pattern(100000, 2));
  EXPECT_EQ(*store->PageCount(PageKind::kChunk), 3u);
}

TEST(LmdbPageStoreTest, MapGrowsInBeginWriteWhenTold) {
  testing::TempDir dir;
  auto store = OpenOrDie(dir.sub("s"), LmdbOptions{.initial_map_bytes = 1 << 20});
  // 20 MiB announced: BeginWrite grows the 1 MiB map first, no retry.
  ASSERT_TRUE(WriteAll(*store, 20, 1 << 20, 20 << 20).ok());
  EXPECT_GE(store->bytes_used(), 20u << 20);
  auto got = store->Get(PageKind::kChunk, 20);
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_EQ(**got, Pattern(1 << 20, 20));
}

TEST(LmdbPageStoreTest, MapFullGivesRetryAndTheRedoSucceeds) {
  testing::TempDir dir;
  auto store = OpenOrDie(dir.sub("s"), LmdbOptions{.initial_map_bytes = 1 << 20});
  ASSERT_TRUE(WriteAll(*store, 1, 1000, 1000).ok());
  // Announcing nothing, 20 MiB overflows the map grown for the slack only.
  Status s = WriteAll(*store, 20, 1 << 20, 0);
  int attempts = 1;
  bool retried = false;
  while (s.code() == StatusCode::kRetry && attempts < 10) {
    retried = true;
    EXPECT_NE(s.message().find("redo the transaction"), std::string::npos) << s.message();
    // The aborted attempt left the last commit.
    EXPECT_EQ(*store->PageCount(PageKind::kChunk), 1u);
    s = WriteAll(*store, 20, 1 << 20, 0);
    ++attempts;
  }
  EXPECT_TRUE(retried);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(*store->PageCount(PageKind::kChunk), 20u);
}

TEST(LmdbPageStoreTest, FullAtMaximumSizeIsNoSpaceAndTheLastCommitSurvives) {
  testing::TempDir dir;
  const std::string folder = dir.sub("s");
  const LmdbOptions small{.initial_map_bytes = 1 << 20, .max_map_bytes = 4 << 20};
  {
    auto store = OpenOrDie(folder, small);
    ASSERT_TRUE(WriteAll(*store, 1, 100000, 100000).ok());
    Status s = WriteAll(*store, 8, 1 << 20, 8 << 20);
    ASSERT_EQ(s.code(), StatusCode::kNoSpace) << s.message();
    EXPECT_NE(s.message().find("store " + folder), std::string::npos) << s.message();
    EXPECT_EQ(*store->PageCount(PageKind::kChunk), 1u);
    // Still usable for writes that fit.
    ASSERT_TRUE(WriteAll(*store, 2, 1000, 2000).ok());
  }
  auto store = OpenOrDie(folder, small);
  ASSERT_NE(store, nullptr);
  auto got = store->Get(PageKind::kChunk, 2);
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_EQ(**got, Pattern(1000, 2));
}

// kill -9 in the middle of a write transaction, after a commit: the commit is
// whole, the unfinished transaction is gone, and the store opens cleanly.
TEST(LmdbPageStoreTest, KillDuringAWriteLeavesTheLastCommit) {
  testing::TempDir dir;
  const std::string folder = dir.sub("s");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    auto s = OpenLmdbPageStore(folder);
    if (!s.ok()) _exit(3);
    PageStore& store = **s;
    if (!WriteAll(store, 4, 300000, 1200000).ok()) _exit(4);
    if (!store.BeginWrite(1 << 20).ok()) _exit(5);
    for (uint32_t i = 1; i <= 8; ++i) (void)store.Put(PageKind::kChunk, i, Pattern(200000, 1000 + i));
    (void)store.Erase(PageKind::kChunk, 1);
    raise(SIGKILL);
    _exit(6);
  }
  int wstatus = 0;
  ASSERT_EQ(waitpid(pid, &wstatus, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(wstatus)) << "child exited with " << WEXITSTATUS(wstatus);
  auto store = OpenOrDie(folder, LmdbOptions{.create = false});
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->PageCount(PageKind::kChunk), 4u);
  for (uint32_t i = 1; i <= 4; ++i) {
    auto got = store->Get(PageKind::kChunk, i);
    ASSERT_TRUE(got.ok() && got->has_value());
    EXPECT_EQ(**got, Pattern(300000, i));
  }
  ASSERT_TRUE(WriteAll(*store, 2, 10, 20).ok());  // the writer lock was released
}

TEST(LmdbPageStoreTest, FoldersThatHoldNoStoreAreRefusedClearly) {
  testing::TempDir dir;
  auto missing = OpenLmdbPageStore(dir.sub("nope"), LmdbOptions{.create = false});
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(missing.status().message(), "store " + dir.sub("nope") + ": no such folder");

  auto empty = OpenLmdbPageStore(dir.path(), LmdbOptions{.create = false});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(empty.status().message(), "store " + dir.path() + ": not an hrad store (no data.mdb in it)");

  std::ofstream(dir.sub("notes.txt")) << "someone's file";
  auto crowded = OpenLmdbPageStore(dir.path());
  ASSERT_FALSE(crowded.ok());
  EXPECT_EQ(crowded.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(crowded.status().message().find("not empty"), std::string::npos);

  std::filesystem::create_directory(dir.sub("junk"));
  {
    std::ofstream f(dir.sub("junk/data.mdb"), std::ios::binary);
    Bytes garbage = Pattern(64 * 1024, 9);
    f.write(reinterpret_cast<const char*>(garbage.data()), static_cast<std::streamsize>(garbage.size()));
  }
  auto junk = OpenLmdbPageStore(dir.sub("junk"), LmdbOptions{.create = false});
  ASSERT_FALSE(junk.ok());
  EXPECT_NE(junk.status().message().find("store " + dir.sub("junk")), std::string::npos) << junk.status().message();
}

}  // namespace
}  // namespace hrad::storage
