#include "hierarchy/radiosity_texture.h"

#include <algorithm>

#include "util/check.h"
#include "util/pool_growth.h"
#include "util/state_archive.h"

namespace hrad {

RadiosityTextures::RadiosityTextures(const Hierarchy& hierarchy) : hierarchy_(&hierarchy) {
  const size_t n = hierarchy.scene().polygon_count();
  chunks_.resize((n + kPolygonsPerChunk - 1) / kPolygonsPerChunk);
  for (uint32_t i = 0; i < chunks_.size(); ++i) {
    chunks_[i].roots = PolygonsIn(i);
    pristine_bytes_ += PristineBytes(i);
  }
  // As built, before any swap: U = B = emission, U' = 0 (MakePristine).
  root_shot_.resize(n);
  for (uint32_t p = 0; p < n; ++p) root_shot_[p] = hierarchy.scene().MaterialOf(p).emission;
}

uint32_t RadiosityTextures::PolygonsIn(uint32_t chunk) const {
  const uint32_t first = chunk * kPolygonsPerChunk;
  return std::min<uint32_t>(kPolygonsPerChunk, static_cast<uint32_t>(hierarchy_->scene().polygon_count()) - first);
}

void RadiosityTextures::MakePristine(uint32_t chunk, Chunk& c) const {
  const Scene& scene = hierarchy_->scene();
  const uint32_t first = chunk * kPolygonsPerChunk;
  const uint32_t n = PolygonsIn(chunk);
  c.first_child.assign(n, kNone);
  c.area.resize(n);
  c.radiosity.resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    c.area[c.Ix(i)] = hierarchy_->Area(first + i);
    c.radiosity[c.Ix(i)] = scene.MaterialOf(first + i).emission;
  }
  c.unshot[0].clear();
  c.unshot[1].clear();
  c.root_next.assign(n, glm::vec3(0.f));
  c.free_blocks.clear();
  c.nodes_in_use = n;
}

void RadiosityTextures::Decode(uint32_t chunk, std::span<const uint8_t> bytes, Chunk& c) const {
  MemoryBytes source(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  StateReader reader(source, 8 * bytes.size() + (uint64_t{1} << 20));
  uint32_t id = 0;
  reader(id);
  if (reader.status().ok() && id != chunk) reader.Fail("the page holds chunk " + std::to_string(id));
  c.ArchiveArrays(reader);
  if (reader.status().ok() && source.remaining() != 0) reader.Fail("bytes left after the arrays");
  if (reader.status().ok()) c.nodes_in_use = NodesInUse(chunk, c);
  if (!reader.status().ok())
    throw TextureBackingError("radiosity texture chunk " + std::to_string(chunk) + ": " + reader.status().message());
}

RadiosityTextures::Chunk& RadiosityTextures::Use(uint32_t chunk) const {
  Chunk& c = chunks_[chunk];
  if (c.state != State::kResident) {
    if (c.state == State::kPristine) {
      MakePristine(chunk, c);
      pristine_bytes_ -= PristineBytes(chunk);
      c.dirty = true;
    } else {
      HRAD_CHECK(backing_ != nullptr);
      backing_->Read(chunk, scratch_);
      Decode(chunk, scratch_, c);
      c.dirty = false;  // the stored copy is the same
      ++chunks_loaded_;
    }
    c.state = State::kResident;
    resident_bytes_ += c.ArrayBytes();
    c.last_use = ++clock_;
    if (backing_ && balancing_) backing_->Balance(chunk);
    return c;
  }
  c.last_use = ++clock_;
  return c;
}

size_t RadiosityTextures::node_count() const {
  size_t n = 0;
  for (const Chunk& c : chunks_) n += c.state == State::kPristine ? 0 : c.nodes_in_use;
  // Pristine chunks hold their roots alone.
  for (uint32_t i = 0; i < chunks_.size(); ++i)
    if (chunks_[i].state == State::kPristine) n += PolygonsIn(i);
  return n;
}

uint32_t RadiosityTextures::Split(TexelId t, const std::array<float, 4>& areas) {
  Invalidate(t.chunk);
  Chunk& c = Change(t.chunk);
  HRAD_CHECK(c.first_child[c.Ix(t.node)] == kNone);
  const uint32_t node = t.node;
  const size_t before = c.ArrayBytes();
  const glm::vec3 b = c.radiosity[c.Ix(node)];
  // The children's U and U' (arrays [parity_] and [parity_ ^ 1]) are the node's.
  const bool root = node < kPolygonsPerChunk;
  const glm::vec3 shot = root ? root_shot_[PolygonOf(t)] : c.unshot[parity_][node - kPolygonsPerChunk];
  const glm::vec3 next = root ? c.root_next[node] : c.unshot[parity_ ^ 1][node - kPolygonsPerChunk];
  const glm::vec3 u0 = parity_ == 0 ? shot : next, u1 = parity_ == 0 ? next : shot;
  c.nodes_in_use += 4;
  if (!c.free_blocks.empty()) {
    const uint32_t first = c.free_blocks.back();
    c.free_blocks.pop_back();
    for (uint32_t k = 0; k < 4; ++k) {
      c.first_child[c.Ix(first + k)] = kNone;
      c.area[c.Ix(first + k)] = areas[k];
      c.radiosity[c.Ix(first + k)] = b;
      c.unshot[0][first + k - kPolygonsPerChunk] = u0, c.unshot[1][first + k - kPolygonsPerChunk] = u1;
    }
    c.first_child[c.Ix(node)] = first;
    return first;  // no capacity changed
  }
  const uint32_t first = c.NextId();
  // Grow by an eighth, not by doubling (capacities are what a budget holds).
  if (c.first_child.size() + 4 > c.first_child.capacity()) {
    const size_t cap = GrownCapacity(c.first_child.capacity());
    c.first_child.reserve(cap), c.area.reserve(cap);
    c.radiosity.reserve(cap), c.unshot[0].reserve(cap - c.roots), c.unshot[1].reserve(cap - c.roots);
  }
  for (uint32_t k = 0; k < 4; ++k) {
    c.first_child.push_back(kNone);
    c.area.push_back(areas[k]);
    c.radiosity.push_back(b);
    c.unshot[0].push_back(u0);
    c.unshot[1].push_back(u1);
  }
  c.first_child[c.Ix(node)] = first;
  resident_bytes_ += c.ArrayBytes() - before;
  return first;
}

void RadiosityTextures::PruneIn(Chunk& c, uint32_t node) {
  const uint32_t first = c.first_child[c.Ix(node)];
  if (first == kNone) return;
  for (uint32_t k = 0; k < 4; ++k) PruneIn(c, first + k);
  c.first_child[c.Ix(node)] = kNone;
  c.free_blocks.push_back(first);
  c.nodes_in_use -= 4;
}

void RadiosityTextures::Prune(TexelId t) {
  Invalidate(t.chunk);
  Chunk& c = Change(t.chunk);
  const size_t before = c.ArrayBytes();  // free_blocks may grow
  PruneIn(c, t.node);
  resident_bytes_ += c.ArrayBytes() - before;
}

void RadiosityTextures::ReflectIn(Chunk& c, uint32_t node, glm::vec3 delta) {
  c.radiosity[c.Ix(node)] += delta;
  c.unshot[parity_ ^ 1][node - kPolygonsPerChunk] = delta;  // never a root: those are Reflect()'s
  if (c.first_child[c.Ix(node)] == kNone) return;
  for (uint32_t k = 0; k < 4; ++k) ReflectIn(c, c.first_child[c.Ix(node)] + k, delta);
}

void RadiosityTextures::Reflect(TexelId t, glm::vec3 delta) {
  Chunk& c = Change(t.chunk);
  if (t.node >= kPolygonsPerChunk) return ReflectIn(c, t.node, delta);
  c.radiosity[c.Ix(t.node)] += delta;
  c.root_next[t.node] = delta;
  if (c.first_child[c.Ix(t.node)] == kNone) return;
  for (uint32_t k = 0; k < 4; ++k) ReflectIn(c, c.first_child[c.Ix(t.node)] + k, delta);
}

void RadiosityTextures::SwapUnshot() {
  // Residency is left as it is: a stored chunk is read into a copy that is
  // dropped (as a checkpoint reads it), so that nothing is evicted or
  // written and the pager's order of use stays the traversal's.
  Chunk stored;
  for (uint32_t i = 0; i < chunks_.size(); ++i) {
    const Chunk* c = &chunks_[i];
    auto out = root_shot_.begin() + size_t{i} * kPolygonsPerChunk;
    if (c->state == State::kPristine) {  // never used: its U' is 0 as built
      std::fill_n(out, c->roots, glm::vec3(0.f));
      continue;
    }
    if (c->state == State::kStored) {
      stored = EmptyChunk(c->roots);
      HRAD_CHECK(backing_ != nullptr);
      backing_->Read(i, scratch_);
      Decode(i, scratch_, stored);
      c = &stored;
    }
    std::copy(c->root_next.begin(), c->root_next.end(), out);
  }
  parity_ ^= 1;
  shot_stamp_ = NextStamp();
}

void RadiosityTextures::ForEachRadiosity(const std::function<void(glm::vec3)>& fn) const {
  for (uint32_t i = 0; i < chunks_.size(); ++i)
    for (const glm::vec3& b : Use(i).radiosity) fn(b);
}

size_t RadiosityTextures::Chunk::ArrayBytes() const {
  return first_child.capacity() * sizeof(uint32_t) + area.capacity() * sizeof(float) +
         (radiosity.capacity() + unshot[0].capacity() + unshot[1].capacity() + root_next.capacity()) *
             sizeof(glm::vec3) +
         free_blocks.capacity() * sizeof(uint32_t);
}

size_t RadiosityTextures::ChunkBytes(uint32_t chunk) const { return chunks_[chunk].ArrayBytes(); }

size_t RadiosityTextures::SplitGrowthBytes(uint32_t chunk) const {
  const Chunk& c = Use(chunk);
  if (!c.free_blocks.empty() || c.first_child.size() + 4 <= c.first_child.capacity()) return 0;
  return (GrownCapacity(c.first_child.capacity()) - c.first_child.capacity()) * kBytesPerNode;
}

void RadiosityTextures::EncodeChunk(uint32_t chunk, std::vector<uint8_t>& out) const {
  Chunk& c = chunks_[chunk];
  HRAD_CHECK(c.state == State::kResident);
  MemoryBytes sink;
  StateWriter writer(sink);
  writer(chunk);
  c.ArchiveArrays(writer);
  HRAD_CHECK(writer.Flush().ok());  // memory never fails
  out = sink.bytes();
}

void RadiosityTextures::Evict(uint32_t chunk) {
  Chunk& c = chunks_[chunk];
  HRAD_CHECK(c.state == State::kResident && backing_ != nullptr);
  const uint32_t nodes = c.nodes_in_use;
  const uint64_t last = c.last_use;
  resident_bytes_ -= c.ArrayBytes();
  c = EmptyChunk(c.roots);
  c.state = State::kStored;
  c.nodes_in_use = nodes;
  c.last_use = last;
  ++chunks_evicted_;
}

void RadiosityTextures::set_shot_cache_entries(size_t entries) {
  size_t n = 0;
  uint32_t bits = 0;
  while (entries >= (size_t{2} << bits)) ++bits;
  if (entries > 0) n = size_t{1} << bits;
  shot_cache_.assign(n, ShotEntry{});
  shot_cache_.shrink_to_fit();
  chunk_stamp_.assign(n > 0 ? chunks_.size() : 0, 0);
  chunk_stamp_.shrink_to_fit();
  shot_shift_ = 64 - bits;
  stamp_ = shot_stamp_ = 1;
}

uint32_t RadiosityTextures::NextStamp() {
  if (++stamp_ == 0) {  // wrapped: every entry goes
    std::fill(shot_cache_.begin(), shot_cache_.end(), ShotEntry{});
    std::fill(chunk_stamp_.begin(), chunk_stamp_.end(), 0);
    stamp_ = 1;
    shot_stamp_ = 1;
  }
  return stamp_;
}

glm::vec3 RadiosityTextures::CachedUnshot(TexelId t) const {
  const uint64_t key = (uint64_t{t.chunk} << 32 | t.node) * 0x9E3779B97F4A7C15ull;
  ShotEntry& e = shot_cache_[shot_shift_ >= 64 ? 0 : key >> shot_shift_];
  if (e.chunk == t.chunk && e.node == t.node && e.stamp >= shot_stamp_ && e.stamp >= chunk_stamp_[t.chunk]) {
    ++shot_cache_hits_;
    return e.unshot;
  }
  const glm::vec3 u = Use(t.chunk).unshot[parity_][t.node - kPolygonsPerChunk];
  e = {t.chunk, t.node, stamp_, u};
  return u;
}

void RadiosityTextures::LoadAll() {
  balancing_ = false;  // all of them stay
  for (uint32_t i = 0; i < chunks_.size(); ++i) Use(i);
  backing_ = nullptr;
}

}  // namespace hrad
