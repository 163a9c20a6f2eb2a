#include "storage/checkpoint.h"

#include <string>

#include <gtest/gtest.h>

#include "storage/byte_io.h"
#include "storage/fault_injecting_page_store.h"
#include "storage/lmdb_page_store.h"
#include "storage/memory_page_store.h"
#include "temp_dir.h"

namespace hrad::storage {
namespace {

using Bytes = std::vector<uint8_t>;

// Half compressible, half noise, so pages go through both codecs' paths.
Bytes Stream(size_t n, uint32_t seed) {
  Bytes b(n);
  uint32_t x = seed;
  for (size_t i = 0; i < n; ++i) {
    x = x * 1664525u + 1013904223u;
    b[i] = (i / 4096) % 2 ? static_cast<uint8_t>(x >> 24) : static_cast<uint8_t>(i / 100);
  }
  return b;
}

CheckpointHeader Header(int64_t iteration) {
  CheckpointHeader h;
  h.scene_hash = 0x1122334455667788ull;
  h.options_hash = 42;
  h.iteration = iteration;
  h.elapsed_s = 12.5;
  h.command = R"({"argv":["hrad","solve","hall.glb"]})";
  return h;
}

// Appends in uneven pieces, as a serialiser would.
Status WriteCheckpoint(PagedStore& store, const Bytes& stream, int64_t iteration, size_t page_bytes = 1 << 20) {
  CheckpointWriter w(store, Header(iteration), page_bytes);
  HRAD_RETURN_IF_ERROR(w.Begin(stream.size()));
  size_t pos = 0, step = 1;
  while (pos < stream.size()) {
    const size_t n = std::min(step, stream.size() - pos);
    HRAD_RETURN_IF_ERROR(w.Append(std::span<const uint8_t>(stream.data() + pos, n)));
    pos += n;
    step = step * 3 + 17;
  }
  return w.Finish();
}

Expected<Bytes> ReadCheckpoint(const PagedStore& store) {
  auto h = ReadCheckpointHeader(store);
  if (!h.ok()) return h.status();
  if (!h->has_value()) return Status::InvalidInput("no checkpoint");
  CheckpointReader r(store, **h);
  Bytes out(static_cast<size_t>((*h)->stream_bytes));
  size_t pos = 0, step = 5;
  while (pos < out.size()) {
    const size_t n = std::min(step, out.size() - pos);
    HRAD_RETURN_IF_ERROR(r.Read(std::span<uint8_t>(out.data() + pos, n)));
    pos += n;
    step = step * 2 + 1;
  }
  HRAD_RETURN_IF_ERROR(r.Finish());
  return out;
}

class StorageCheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(OpenOrInitStore(paged_).ok()); }
  uint64_t CheckpointPages() { return *base_->PageCount(PageKind::kCheckpoint); }

  std::unique_ptr<PageStore> base_ = NewMemoryPageStore();
  FaultInjectingPageStore faulty_{*base_, {}};
  PagedStore paged_{faulty_};
};

TEST_F(StorageCheckpointTest, StreamRoundTripsBitExact) {
  const Bytes stream = Stream((5 << 20) + 123, 1);
  ASSERT_TRUE(WriteCheckpoint(paged_, stream, 7).ok());
  EXPECT_EQ(CheckpointPages(), 6u);
  auto h = ReadCheckpointHeader(paged_);
  ASSERT_TRUE(h.ok() && h->has_value());
  EXPECT_EQ((*h)->iteration, 7);
  EXPECT_EQ((*h)->scene_hash, 0x1122334455667788ull);
  EXPECT_EQ((*h)->options_hash, 42u);
  EXPECT_EQ((*h)->elapsed_s, 12.5);
  EXPECT_EQ((*h)->command, Header(7).command);
  EXPECT_EQ((*h)->stream_bytes, stream.size());
  EXPECT_EQ((*h)->page_count, 6u);
  auto back = ReadCheckpoint(paged_);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(*back, stream);
}

TEST_F(StorageCheckpointTest, ASmallerCheckpointReplacesTheLargerOne) {
  ASSERT_TRUE(WriteCheckpoint(paged_, Stream(5 << 20, 1), 1).ok());
  EXPECT_EQ(CheckpointPages(), 5u);
  const Bytes second = Stream((1 << 20) + 1, 2);
  ASSERT_TRUE(WriteCheckpoint(paged_, second, 2).ok());
  EXPECT_EQ(CheckpointPages(), 2u);
  auto back = ReadCheckpoint(paged_);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(*back, second);
  ASSERT_TRUE(WriteCheckpoint(paged_, {}, 3).ok());  // an empty stream: no pages
  EXPECT_EQ(CheckpointPages(), 0u);
  back = ReadCheckpoint(paged_);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(back->empty());
}

TEST_F(StorageCheckpointTest, AKilledSecondCheckpointLeavesTheFirstWhole) {
  const Bytes first = Stream(3 << 20, 1);
  ASSERT_TRUE(WriteCheckpoint(paged_, first, 1).ok());
  // The commit fails (the process "dies" there), then a put in the middle.
  faulty_.set_plan(FaultPlan{.fail_commit_at = faulty_.commits()});
  EXPECT_FALSE(WriteCheckpoint(paged_, Stream(2 << 20, 2), 2).ok());
  faulty_.set_plan(FaultPlan{.fail_put_at = faulty_.puts() + 1});
  EXPECT_FALSE(WriteCheckpoint(paged_, Stream(5 << 20, 3), 3).ok());
  faulty_.set_plan({});
  auto h = ReadCheckpointHeader(paged_);
  ASSERT_TRUE(h.ok() && h->has_value());
  EXPECT_EQ((*h)->iteration, 1);
  auto back = ReadCheckpoint(paged_);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(*back, first);
}

TEST_F(StorageCheckpointTest, AnyCorruptPageIsDetected) {
  const Bytes stream = Stream((4 << 20) + 5, 1);
  ASSERT_TRUE(WriteCheckpoint(paged_, stream, 1).ok());
  auto h = ReadCheckpointHeader(paged_);
  ASSERT_TRUE(h.ok() && h->has_value());
  for (int64_t k = 0; k < 5; ++k) {
    faulty_.set_plan(FaultPlan{.flip_bit_on_get_at = faulty_.gets() + k, .flip_bit_index = 1000003u * uint64_t(k + 1)});
    CheckpointReader r(paged_, **h);
    Bytes out(stream.size());
    Status s = r.Read(out);
    EXPECT_EQ(s.code(), StatusCode::kCorrupt) << k;
    EXPECT_NE(s.message().find("checkpoint page " + std::to_string(k + 1)), std::string::npos) << s.message();
    EXPECT_EQ(r.Read(std::span<uint8_t>(out.data(), 1)).code(), StatusCode::kCorrupt);  // errors stick
  }
}

TEST_F(StorageCheckpointTest, MissingPageShortStreamAndWrongContentAreCorrupt) {
  const Bytes stream = Stream(3 << 20, 1);
  ASSERT_TRUE(WriteCheckpoint(paged_, stream, 1).ok());
  const CheckpointHeader h = **ReadCheckpointHeader(paged_);
  Bytes out(stream.size());
  {
    CheckpointReader r(paged_, h);
    EXPECT_EQ(r.Read(std::span<uint8_t>(out.data(), 10)).code(), StatusCode::kOk);
    EXPECT_EQ(r.remaining(), stream.size() - 10);
    EXPECT_EQ(r.Finish().code(), StatusCode::kCorrupt);  // bytes left unread
  }
  {
    CheckpointReader r(paged_, h);
    Bytes more(stream.size() + 1);
    EXPECT_EQ(r.Read(more).code(), StatusCode::kCorrupt);  // past the end
  }
  // A valid page with other content: only the stream CRC can tell.
  ASSERT_TRUE(paged_.BeginWrite(1 << 20).ok());
  ASSERT_TRUE(paged_.PutPage(PageKind::kCheckpoint, 2, Stream(1 << 20, 99)).ok());
  ASSERT_TRUE(paged_.Commit().ok());
  {
    CheckpointReader r(paged_, h);
    Status s = r.Read(out);
    EXPECT_EQ(s.code(), StatusCode::kCorrupt);
    EXPECT_NE(s.message().find("stream checksum mismatch"), std::string::npos) << s.message();
  }
  // A short page.
  ASSERT_TRUE(paged_.BeginWrite(1 << 20).ok());
  ASSERT_TRUE(paged_.PutPage(PageKind::kCheckpoint, 2, Stream(1000, 99)).ok());
  ASSERT_TRUE(paged_.Commit().ok());
  {
    CheckpointReader r(paged_, h);
    EXPECT_EQ(r.Read(out).code(), StatusCode::kCorrupt);
  }
  ASSERT_TRUE(paged_.BeginWrite(0).ok());
  ASSERT_TRUE(paged_.Erase(PageKind::kCheckpoint, 2).ok());
  ASSERT_TRUE(paged_.Commit().ok());
  {
    CheckpointReader r(paged_, h);
    Status s = r.Read(out);
    EXPECT_EQ(s.code(), StatusCode::kCorrupt);
    EXPECT_NE(s.message().find("checkpoint page 2 is missing"), std::string::npos) << s.message();
    EXPECT_EQ(s.message().rfind("memory store: ", 0), 0u) << s.message();
  }
  // A header claiming a longer stream than the pages hold.
  CheckpointHeader longer = h;
  longer.stream_bytes += 5;
  longer.page_count = 3;
  ASSERT_TRUE(WriteCheckpoint(paged_, stream, 2).ok());
  {
    CheckpointReader r(paged_, longer);
    Bytes all(longer.stream_bytes);
    EXPECT_EQ(r.Read(all).code(), StatusCode::kCorrupt);
  }
}

TEST_F(StorageCheckpointTest, ForeignStoresAndOtherVersionsAreRefused) {
  auto put_identity = [](PagedStore& p, const Bytes& bytes) {
    ASSERT_TRUE(p.BeginWrite(100).ok());
    ASSERT_TRUE(p.PutPage(PageKind::kMeta, kIdentityPageId, bytes).ok());
    ASSERT_TRUE(p.Commit().ok());
  };
  Bytes foreign(kStoreMagic.begin(), kStoreMagic.end());
  foreign[0] = 'H';
  PutLE<uint32_t>(foreign, 1);
  put_identity(paged_, foreign);
  Status s = OpenOrInitStore(paged_);
  EXPECT_EQ(s.code(), StatusCode::kInvalidInput);
  EXPECT_EQ(s.message(), "memory store: not an hrad store (foreign identity page)");

  Bytes newer(kStoreMagic.begin(), kStoreMagic.end());
  PutLE<uint32_t>(newer, 2);
  put_identity(paged_, newer);
  s = OpenOrInitStore(paged_);
  EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  EXPECT_EQ(s.message(), "memory store: store format version 2, this hrad reads 1");

  // Pages but no identity: someone else's store.
  auto other = NewMemoryPageStore();
  ASSERT_TRUE(other->BeginWrite(0).ok());
  ASSERT_TRUE(other->Put(PageKind::kChunk, 1, Bytes{1, 2, 3}).ok());
  ASSERT_TRUE(other->Commit().ok());
  PagedStore other_paged(*other);
  EXPECT_EQ(OpenOrInitStore(other_paged).code(), StatusCode::kInvalidInput);

  // An identity page that is not even a page.
  auto raw = NewMemoryPageStore();
  ASSERT_TRUE(raw->BeginWrite(0).ok());
  ASSERT_TRUE(raw->Put(PageKind::kMeta, 0, Bytes(40, 7)).ok());
  ASSERT_TRUE(raw->Commit().ok());
  PagedStore raw_paged(*raw);
  EXPECT_EQ(OpenOrInitStore(raw_paged).code(), StatusCode::kCorrupt);
}

TEST_F(StorageCheckpointTest, HeaderOfANewerVersionOrDamagedIsRefused) {
  Bytes newer;
  PutLE<uint32_t>(newer, kCheckpointFormatVersion + 1);
  newer.resize(80, 0);
  ASSERT_TRUE(paged_.BeginWrite(100).ok());
  ASSERT_TRUE(paged_.PutPage(PageKind::kMeta, kCheckpointHeaderPageId, newer).ok());
  ASSERT_TRUE(paged_.Commit().ok());
  auto h = ReadCheckpointHeader(paged_);
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.status().code(), StatusCode::kUnsupported);
  EXPECT_EQ(h.status().message(), "memory store: meta page 1: checkpoint format version " +
                                      std::to_string(kCheckpointFormatVersion + 1) + ", this hrad reads " +
                                      std::to_string(kCheckpointFormatVersion));

  // A valid header, cut at every length, and with a hostile command length.
  ASSERT_TRUE(WriteCheckpoint(paged_, Stream(1000, 1), 1).ok());
  const Bytes good = **paged_.GetPage(PageKind::kMeta, kCheckpointHeaderPageId);
  for (size_t n = 0; n < good.size(); ++n) {
    ASSERT_TRUE(paged_.BeginWrite(100).ok());
    ASSERT_TRUE(paged_.PutPage(PageKind::kMeta, kCheckpointHeaderPageId, std::span(good.data(), n)).ok());
    ASSERT_TRUE(paged_.Commit().ok());
    ASSERT_EQ(ReadCheckpointHeader(paged_).status().code(), StatusCode::kCorrupt) << n;
  }
  Bytes hostile = good;
  hostile[56] = hostile[57] = hostile[58] = hostile[59] = 0xFF;  // the command's length
  ASSERT_TRUE(paged_.BeginWrite(100).ok());
  ASSERT_TRUE(paged_.PutPage(PageKind::kMeta, kCheckpointHeaderPageId, hostile).ok());
  ASSERT_TRUE(paged_.Commit().ok());
  EXPECT_EQ(ReadCheckpointHeader(paged_).status().code(), StatusCode::kCorrupt);
}

TEST(StorageCheckpointLmdbTest, CheckpointSurvivesReopenAndRetryRedoSucceeds) {
  testing::TempDir dir;
  const std::string folder = dir.sub("s");
  const Bytes stream = Stream(20 << 20, 5);
  {
    auto store = OpenLmdbPageStore(folder, LmdbOptions{.initial_map_bytes = 1 << 20});
    ASSERT_TRUE(store.ok()) << store.status().message();
    PagedStore paged(**store);
    ASSERT_TRUE(OpenOrInitStore(paged).ok());
    // Announcing too little overflows the tiny map: Retry, then the redo fits.
    CheckpointWriter w(paged, Header(4));
    Status s = w.Begin(0);
    for (size_t pos = 0; s.ok() && pos < stream.size(); pos += 1 << 16) {
      s = w.Append(std::span<const uint8_t>(stream.data() + pos, 1 << 16));
    }
    if (s.ok()) s = w.Finish();
    int redo = 0;
    while (s.code() == StatusCode::kRetry && redo++ < 8) s = WriteCheckpoint(paged, stream, 4);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  auto store = OpenLmdbPageStore(folder, LmdbOptions{.create = false});
  ASSERT_TRUE(store.ok()) << store.status().message();
  PagedStore paged(**store);
  ASSERT_TRUE(OpenOrInitStore(paged).ok());
  auto back = ReadCheckpoint(paged);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(*back, stream);
}

}  // namespace
}  // namespace hrad::storage
