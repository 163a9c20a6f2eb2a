#include "solver/texture_pager.h"

#include <algorithm>

#include "util/memory.h"

namespace hrad {

namespace {
constexpr storage::PageKind kKind = storage::PageKind::kChunk;
// Store look-ups between two checks of the mapped bytes (/proc/self/statm):
// between two checks the map may grow by this many chunks past its limit.
constexpr uint64_t kReadsPerCheck = 8;
}  // namespace

TexturePagingPlan PlanTexturePaging(uint64_t polygons, uint64_t budget_bytes) {
  constexpr uint64_t kLeastChunks = 8;
  const uint64_t share = budget_bytes / 4;
  const uint64_t always = polygons * (RadiosityTextures::kBytesPerNode - RadiosityTextures::kChunkBytesPerRoot);
  // The chunks' floor where the roots take the whole share: 16 chunks of
  // roots with a node below each (a subdivided chunk is 2-3x its roots'
  // bytes), at most a thirty-second of the budget taken from the links,
  // and never less than kLeastChunks chunks' roots alone. Measured on MH
  // (doc/storage.md, "The chunks' floor"): at the old floor of 8 chunks'
  // roots (0.16 MiB, 2-3 real chunks) 1.32x the in-core time and 45 K
  // chunks read back an iteration, at 0.5 MiB 1.04x, at 1 MiB 1.01x.
  const uint64_t roots_only = kLeastChunks * RadiosityTextures::kPolygonsPerChunk * RadiosityTextures::kChunkBytesPerRoot;
  const uint64_t floor = std::max<uint64_t>(
      roots_only, std::min<uint64_t>(16 * RadiosityTextures::kPolygonsPerChunk * RadiosityTextures::kBytesPerNode,
                                     budget_bytes / 32));
  TexturePagingPlan plan;
  plan.cap_bytes = std::max<uint64_t>(share > always ? share - always : 0, floor);
  plan.mapped_bytes = plan.cap_bytes / 4 + (uint64_t{64} << 10);
  plan.page = budget_bytes > 0 && polygons > kLeastChunks * RadiosityTextures::kPolygonsPerChunk &&
              always + plan.cap_bytes + plan.mapped_bytes < polygons * RadiosityTextures::kBytesPerNode;
  return plan;
}

TexturePager::TexturePager(RadiosityTextures& textures, storage::PagedStore& store, uint64_t cap_bytes,
                           uint64_t mapped_limit_bytes, EvictionPolicy policy, double shot_cache_share)
    : textures_(textures),
      store_(store),
      cap_(cap_bytes),
      mapped_limit_(mapped_limit_bytes),
      shared_baseline_(SharedResidentBytes()),
      policy_(policy),
      loaded_at_(textures.chunk_count(), 0) {
  textures_.set_backing(this);
  // The shot cache's bytes come out of the cap: the budget counts the same.
  const size_t before = textures_.shot_cache_bytes();
  textures_.set_shot_cache_entries(static_cast<size_t>(shot_cache_share * static_cast<double>(cap_bytes)) /
                                   RadiosityTextures::kShotEntryBytes);
  const size_t taken = textures_.shot_cache_bytes() - before;
  cap_ = cap_bytes > taken ? cap_bytes - taken : 0;
}

TexturePager::~TexturePager() {
  textures_.set_shot_cache_entries(0);
  textures_.set_backing(nullptr);
}

void TexturePager::Fail(const Status& status) {
  if (failure_.empty()) failure_ = "radiosity textures paging stopped: " + status.message() + " (the solve goes on in core)";
  enabled_ = false;
}

void TexturePager::BoundMappedMemory() {
  reads_since_check_ = 0;
  if (SharedResidentBytes() > shared_baseline_ + mapped_limit_) store_.store().ReleaseMemory();
}

void TexturePager::Read(uint32_t chunk, std::vector<uint8_t>& bytes) {
  auto page = store_.GetPage(kKind, chunk);
  if (!page.ok()) throw TextureBackingError(page.status().message());
  if (!page->has_value())
    throw TextureBackingError("store " + store_.store().name() + ": radiosity texture chunk " + std::to_string(chunk) +
                              " is missing");
  bytes = std::move(**page);
  loaded_at_[chunk] = ++reads_;
  if (++reads_since_check_ >= kReadsPerCheck) BoundMappedMemory();
}

void TexturePager::Balance(uint32_t keep) {
  const uint64_t resident = textures_.resident_bytes();
  resident_peak_ = std::max(resident_peak_, resident);
  if (!enabled_ || resident <= cap_) return;
  EvictBatch(keep);
}

bool TexturePager::WriteAndCommit(const std::vector<uint32_t>& dirty) {
  // A map that had to grow aborts the transaction (kRetry): write it again.
  for (int attempt = 0; attempt < 3; ++attempt) {
    uint64_t expected = 0;
    for (uint32_t c : dirty) expected += textures_.ChunkBytes(c);
    Status st = store_.BeginWrite(expected + expected / 8);
    for (size_t i = 0; st.ok() && i < dirty.size(); ++i) {
      textures_.EncodeChunk(dirty[i], bytes_);
      st = store_.PutPage(kKind, dirty[i], bytes_);
    }
    if (st.ok()) st = store_.Commit();
    if (st.ok()) {
      chunks_written_ += dirty.size();
      BoundMappedMemory();
      return true;
    }
    if (st.code() != StatusCode::kRetry) {
      store_.Abort();
      Fail(st);
      return false;
    }
  }
  Fail(Status::IoError("store " + store_.store().name() + ": the map kept growing"));
  return false;
}

void TexturePager::EvictBatch(uint32_t keep) {
  // Victims, oldest first by the policy's clock, until a quarter of the
  // cap is free.
  std::vector<std::pair<uint64_t, uint32_t>> resident;
  for (uint32_t c = 0; c < textures_.chunk_count(); ++c) {
    if (!textures_.IsResident(c) || c == keep) continue;
    if (loaded_at_[c] == 0) loaded_at_[c] = ++reads_;  // made in memory, never read: loaded now
    resident.push_back({policy_ == EvictionPolicy::kOldestLoaded ? loaded_at_[c] : textures_.LastUse(c), c});
  }
  std::sort(resident.begin(), resident.end());
  const uint64_t target = cap_ - cap_ / 4;
  uint64_t bytes = textures_.resident_bytes();
  std::vector<uint32_t> victims, dirty;
  for (size_t i = 0; i < resident.size() && bytes > target; ++i) {
    const uint32_t c = resident[i].second;
    victims.push_back(c);
    if (textures_.IsDirty(c)) dirty.push_back(c);
    bytes -= std::min<uint64_t>(bytes, textures_.ChunkBytes(c));
  }
  if (!dirty.empty() && !WriteAndCommit(dirty)) return;  // kept in memory
  for (uint32_t c : victims) {
    textures_.Evict(c);
    loaded_at_[c] = 0;
  }
}

}  // namespace hrad
