// The PageStore contract, run against every implementation.
#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <random>

#include "storage/lmdb_page_store.h"
#include "storage/memory_page_store.h"
#include "storage/page_store.h"
#include "temp_dir.h"

namespace hrad::storage {
namespace {

using Bytes = std::vector<uint8_t>;

Bytes B(std::string_view s) { return Bytes(s.begin(), s.end()); }

struct StoreFactory {
  std::string name;
  std::function<std::unique_ptr<PageStore>(const std::string& folder)> open;
  friend void PrintTo(const StoreFactory& f, std::ostream* os) { *os << f.name; }
};

class PageStoreContractTest : public ::testing::TestWithParam<StoreFactory> {
 protected:
  void SetUp() override {
    store_ = GetParam().open(dir_.sub("store"));
    ASSERT_NE(store_, nullptr);
  }
  Bytes GetOrDie(PageKind kind, uint32_t id) {
    auto got = store_->Get(kind, id);
    EXPECT_TRUE(got.ok()) << got.status().message();
    if (!got.ok() || !got->has_value()) return B("<absent>");
    return **got;
  }
  bool Absent(PageKind kind, uint32_t id) {
    auto got = store_->Get(kind, id);
    EXPECT_TRUE(got.ok()) << got.status().message();
    return got.ok() && !got->has_value();
  }
  uint64_t Count(PageKind kind) {
    auto n = store_->PageCount(kind);
    EXPECT_TRUE(n.ok()) << n.status().message();
    return n.ok() ? *n : ~uint64_t{0};
  }
  void Write(PageKind kind, uint32_t id, const Bytes& b) {
    ASSERT_TRUE(store_->BeginWrite(b.size()).ok());
    ASSERT_TRUE(store_->Put(kind, id, b).ok());
    ASSERT_TRUE(store_->Commit().ok());
  }

  testing::TempDir dir_;
  std::unique_ptr<PageStore> store_;
};

TEST_P(PageStoreContractTest, PutGetErase) {
  EXPECT_TRUE(Absent(PageKind::kChunk, 5));
  Write(PageKind::kChunk, 5, B("abc"));
  EXPECT_EQ(GetOrDie(PageKind::kChunk, 5), B("abc"));
  EXPECT_TRUE(Absent(PageKind::kChunk, 6));
  EXPECT_TRUE(Absent(PageKind::kLinkBranch, 5));  // kinds are separate key spaces
  Write(PageKind::kChunk, 5, B("replaced"));
  EXPECT_EQ(GetOrDie(PageKind::kChunk, 5), B("replaced"));
  Write(PageKind::kChunk, 7, B(""));  // an empty page is a page
  EXPECT_EQ(GetOrDie(PageKind::kChunk, 7), B(""));
  ASSERT_TRUE(store_->BeginWrite(0).ok());
  ASSERT_TRUE(store_->Erase(PageKind::kChunk, 5).ok());
  ASSERT_TRUE(store_->Erase(PageKind::kChunk, 99).ok());  // absent: ok
  ASSERT_TRUE(store_->Commit().ok());
  EXPECT_TRUE(Absent(PageKind::kChunk, 5));
  EXPECT_EQ(Count(PageKind::kChunk), 1u);
}

TEST_P(PageStoreContractTest, ForEachVisitsInIncreasingIdOrderAndStopsAtAnError) {
  // 1 and 256 (and 65536 ...) order differently as little-endian byte strings.
  const std::vector<uint32_t> ids = {7, 1, 4294967295u, 0, 256, 65536, 2, 300, 16777216};
  ASSERT_TRUE(store_->BeginWrite(0).ok());
  for (uint32_t id : ids) ASSERT_TRUE(store_->Put(PageKind::kElementSubtree, id, B(std::to_string(id))).ok());
  ASSERT_TRUE(store_->Put(PageKind::kLinkBranch, 3, B("other kind")).ok());
  ASSERT_TRUE(store_->Commit().ok());
  std::vector<uint32_t> seen;
  ASSERT_TRUE(store_->ForEach(PageKind::kElementSubtree, [&](uint32_t id, std::span<const uint8_t> b) {
    EXPECT_EQ(Bytes(b.begin(), b.end()), B(std::to_string(id)));
    seen.push_back(id);
    return Status::Ok();
  }).ok());
  std::vector<uint32_t> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(seen, sorted);

  int calls = 0;
  Status s = store_->ForEach(PageKind::kElementSubtree, [&](uint32_t id, std::span<const uint8_t>) {
    ++calls;
    return id == 7 ? Status::Corrupt("stop at 7") : Status::Ok();
  });
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_EQ(s.message(), "stop at 7");
  EXPECT_EQ(calls, 4);  // 0, 1, 2, 7
}

TEST_P(PageStoreContractTest, AbortUndoesAndCommitPublishes) {
  Write(PageKind::kMeta, 1, B("one"));
  ASSERT_TRUE(store_->BeginWrite(0).ok());
  ASSERT_TRUE(store_->Put(PageKind::kMeta, 1, B("uno")).ok());
  ASSERT_TRUE(store_->Put(PageKind::kMeta, 2, B("two")).ok());
  store_->Abort();
  EXPECT_EQ(GetOrDie(PageKind::kMeta, 1), B("one"));
  EXPECT_TRUE(Absent(PageKind::kMeta, 2));
  EXPECT_EQ(Count(PageKind::kMeta), 1u);

  ASSERT_TRUE(store_->BeginWrite(0).ok());
  ASSERT_TRUE(store_->Erase(PageKind::kMeta, 1).ok());
  store_->Abort();
  EXPECT_EQ(GetOrDie(PageKind::kMeta, 1), B("one"));
  store_->Abort();  // none open: a no-op

  ASSERT_TRUE(store_->BeginWrite(0).ok());
  ASSERT_TRUE(store_->Put(PageKind::kMeta, 2, B("two")).ok());
  ASSERT_TRUE(store_->Commit().ok());
  EXPECT_EQ(GetOrDie(PageKind::kMeta, 2), B("two"));
}

TEST_P(PageStoreContractTest, ReadsSeeTheOpenTransactionsOwnWrites) {
  ASSERT_TRUE(store_->BeginWrite(0).ok());
  for (uint32_t id = 1; id <= 5; ++id) ASSERT_TRUE(store_->Put(PageKind::kChunk, id, B("old")).ok());
  ASSERT_TRUE(store_->Commit().ok());

  ASSERT_TRUE(store_->BeginWrite(0).ok());
  ASSERT_TRUE(store_->Put(PageKind::kChunk, 2, B("new")).ok());
  ASSERT_TRUE(store_->Put(PageKind::kChunk, 9, B("added")).ok());
  ASSERT_TRUE(store_->Erase(PageKind::kChunk, 4).ok());
  ASSERT_TRUE(store_->Erase(PageKind::kChunk, 77).ok());
  EXPECT_EQ(GetOrDie(PageKind::kChunk, 2), B("new"));
  EXPECT_EQ(GetOrDie(PageKind::kChunk, 9), B("added"));
  EXPECT_TRUE(Absent(PageKind::kChunk, 4));
  EXPECT_EQ(Count(PageKind::kChunk), 5u);  // 1 2 3 5 9
  std::vector<std::pair<uint32_t, Bytes>> seen;
  ASSERT_TRUE(store_->ForEach(PageKind::kChunk, [&](uint32_t id, std::span<const uint8_t> b) {
    seen.emplace_back(id, Bytes(b.begin(), b.end()));
    return Status::Ok();
  }).ok());
  const std::vector<std::pair<uint32_t, Bytes>> want = {
      {1, B("old")}, {2, B("new")}, {3, B("old")}, {5, B("old")}, {9, B("added")}};
  EXPECT_EQ(seen, want);
  ASSERT_TRUE(store_->Commit().ok());
  EXPECT_EQ(Count(PageKind::kChunk), 5u);
  EXPECT_TRUE(Absent(PageKind::kChunk, 4));
}

TEST_P(PageStoreContractTest, ManyPages) {
  std::mt19937 rng(3);
  std::vector<Bytes> pages(5000);
  ASSERT_TRUE(store_->BeginWrite(5000 * 300).ok());
  for (uint32_t id = 0; id < pages.size(); ++id) {
    pages[id].resize(rng() % 600);
    for (auto& b : pages[id]) b = static_cast<uint8_t>(rng());
    ASSERT_TRUE(store_->Put(PageKind::kLinkBranch, id * 3, pages[id]).ok());
  }
  ASSERT_TRUE(store_->Commit().ok());
  EXPECT_EQ(Count(PageKind::kLinkBranch), pages.size());
  for (uint32_t id = 0; id < pages.size(); ++id) ASSERT_EQ(GetOrDie(PageKind::kLinkBranch, id * 3), pages[id]);
  EXPECT_GE(store_->bytes_used(), 5000u * 300 / 2);
}

TEST_P(PageStoreContractTest, PageOf8MiB) {
  Bytes big(8 << 20);
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<uint8_t>(i * 2654435761u >> 13);
  ASSERT_TRUE(store_->BeginWrite(big.size()).ok());
  ASSERT_TRUE(store_->Put(PageKind::kChunk, 1, big).ok());
  EXPECT_EQ(GetOrDie(PageKind::kChunk, 1), big);  // in the transaction
  ASSERT_TRUE(store_->Commit().ok());
  EXPECT_EQ(GetOrDie(PageKind::kChunk, 1), big);
  EXPECT_GE(store_->bytes_used(), big.size());
}

TEST_P(PageStoreContractTest, MisuseIsAnErrorNotACrash) {
  EXPECT_FALSE(store_->Put(PageKind::kChunk, 1, B("x")).ok());  // no transaction
  EXPECT_FALSE(store_->Erase(PageKind::kChunk, 1).ok());
  EXPECT_FALSE(store_->Commit().ok());
  ASSERT_TRUE(store_->BeginWrite(0).ok());
  EXPECT_FALSE(store_->BeginWrite(0).ok());
  store_->Abort();
  EXPECT_FALSE(store_->Get(static_cast<PageKind>(9), 1).ok());
  EXPECT_NE(store_->name(), "");
}

INSTANTIATE_TEST_SUITE_P(
    Stores, PageStoreContractTest,
    ::testing::Values(StoreFactory{"memory", [](const std::string&) { return NewMemoryPageStore(); }},
                      StoreFactory{"lmdb",
                                   [](const std::string& folder) -> std::unique_ptr<PageStore> {
                                     auto s = OpenLmdbPageStore(folder);
                                     EXPECT_TRUE(s.ok()) << s.status().message();
                                     return s.ok() ? std::move(*s) : nullptr;
                                   }}),
    [](const ::testing::TestParamInfo<StoreFactory>& p) { return p.param.name; });

}  // namespace
}  // namespace hrad::storage
