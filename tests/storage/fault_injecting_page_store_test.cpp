#include "storage/fault_injecting_page_store.h"

#include <gtest/gtest.h>

#include "storage/lmdb_page_store.h"
#include "storage/memory_page_store.h"
#include "storage/paged_store.h"
#include "temp_dir.h"

namespace hrad::storage {
namespace {

using Bytes = std::vector<uint8_t>;

Bytes Page(uint32_t id, size_t n = 5000) {
  Bytes b(n);
  for (size_t i = 0; i < n; ++i) b[i] = static_cast<uint8_t>((i * 31 + id) % 251);
  return b;
}

// The state every test starts from: chunk pages 1..3 committed.
void CommitThree(PageStore& store) {
  ASSERT_TRUE(store.BeginWrite(15000).ok());
  for (uint32_t id = 1; id <= 3; ++id) ASSERT_TRUE(store.Put(PageKind::kChunk, id, Page(id)).ok());
  ASSERT_TRUE(store.Commit().ok());
}

void ExpectThree(const PageStore& store) {
  auto n = store.PageCount(PageKind::kChunk);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 3u);
  for (uint32_t id = 1; id <= 3; ++id) {
    auto got = store.Get(PageKind::kChunk, id);
    ASSERT_TRUE(got.ok() && got->has_value()) << id;
    EXPECT_EQ(**got, Page(id)) << id;
  }
  EXPECT_FALSE(store.Get(PageKind::kChunk, 4)->has_value());
}

// Overwrites 1..3 and adds 4..6, the transaction a fault interrupts.
Status Rewrite(PageStore& store) {
  HRAD_RETURN_IF_ERROR(store.BeginWrite(30000));
  for (uint32_t id = 1; id <= 6; ++id) HRAD_RETURN_IF_ERROR(store.Put(PageKind::kChunk, id, Page(id + 100)));
  return store.Commit();
}

TEST(FaultInjectingPageStoreTest, FailingPutKeepsTheLastCommit) {
  for (StatusCode code : {StatusCode::kIoError, StatusCode::kNoSpace, StatusCode::kRetry}) {
    auto base = NewMemoryPageStore();
    FaultInjectingPageStore store(*base, {});
    CommitThree(store);
    EXPECT_EQ(store.puts(), 3);
    store.set_plan(FaultPlan{.fail_put_at = store.puts() + 4, .put_failure = code});
    Status s = Rewrite(store);
    EXPECT_EQ(s.code(), code);
    EXPECT_NE(s.message().find("chunk page 5"), std::string::npos) << s.message();
    ExpectThree(*base);
    ExpectThree(store);
    ASSERT_TRUE(Rewrite(store).ok());  // the fault was one-shot
    EXPECT_EQ(*base->PageCount(PageKind::kChunk), 6u);
  }
}

TEST(FaultInjectingPageStoreTest, DiskFullIsNoSpaceAndTheLmdbStoreReopensWithItsLastCommit) {
  testing::TempDir dir;
  const std::string folder = dir.sub("s");
  {
    auto base = OpenLmdbPageStore(folder);
    ASSERT_TRUE(base.ok()) << base.status().message();
    FaultInjectingPageStore store(**base, {});
    CommitThree(store);
    store.set_plan(FaultPlan{.disk_full_after_bytes = store.bytes_put() + 12000});
    Status s = Rewrite(store);
    EXPECT_EQ(s.code(), StatusCode::kNoSpace);
    EXPECT_NE(s.message().find("no space left on the device"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("store " + folder), std::string::npos) << s.message();
    // Full stays full: a small transaction fails too, at Put or at Commit.
    ASSERT_TRUE(store.BeginWrite(10).ok());
    EXPECT_EQ(store.Commit().code(), StatusCode::kNoSpace);
    ExpectThree(**base);
  }
  auto reopened = OpenLmdbPageStore(folder, LmdbOptions{.create = false});
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  ExpectThree(**reopened);
}

TEST(FaultInjectingPageStoreTest, FailingCommitAbortsUnderneath) {
  auto base = NewMemoryPageStore();
  FaultInjectingPageStore store(*base, {});
  CommitThree(store);
  store.set_plan(FaultPlan{.fail_commit_at = store.commits()});
  EXPECT_EQ(Rewrite(store).code(), StatusCode::kIoError);
  ExpectThree(*base);
  ASSERT_TRUE(store.BeginWrite(0).ok());  // no transaction was left open
  store.Abort();
}

TEST(FaultInjectingPageStoreTest, FlippedOrTruncatedBytesAreCorruptThroughPagedStore) {
  auto base = NewMemoryPageStore();
  FaultInjectingPageStore faulty(*base, {});
  PagedStore paged(faulty);
  ASSERT_TRUE(paged.BeginWrite(10000).ok());
  ASSERT_TRUE(paged.PutPage(PageKind::kChunk, 3, Page(3)).ok());
  ASSERT_TRUE(paged.Commit().ok());
  for (uint64_t bit : {0ull, 77ull, 12345ull, 999999ull}) {
    faulty.set_plan(FaultPlan{.flip_bit_on_get_at = faulty.gets(), .flip_bit_index = bit});
    auto got = paged.GetPage(PageKind::kChunk, 3);
    ASSERT_FALSE(got.ok()) << bit;
    EXPECT_EQ(got.status().code(), StatusCode::kCorrupt);
    EXPECT_EQ(got.status().message().rfind("memory store: chunk page 3: ", 0), 0u) << got.status().message();
  }
  faulty.set_plan(FaultPlan{.truncate_on_get_at = faulty.gets()});
  auto got = paged.GetPage(PageKind::kChunk, 3);
  ASSERT_FALSE(got.ok());
  EXPECT_EQ(got.status().code(), StatusCode::kCorrupt);
  // No fault planned for this Get: the page is intact underneath.
  got = paged.GetPage(PageKind::kChunk, 3);
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_EQ(**got, Page(3));
  EXPECT_EQ(paged.stats().pages_read, 1u);
  EXPECT_EQ(paged.stats().pages_written, 1u);
  EXPECT_EQ(paged.stats().raw_bytes_written, 5000u);
  EXPECT_LT(paged.stats().stored_bytes_written, 5000u);
}

}  // namespace
}  // namespace hrad::storage
