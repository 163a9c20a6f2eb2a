// Radiosity textures (the paper's section 5.2): per input polygon, the
// radiosity and unshot radiosity of its finest subdivision, kept when the
// subdivision itself (the element nodes and their links) is removed.
//
// A polygon's texture is an adaptive quadtree that mirrors the element
// subdivision (the same four children in the same order as
// Hierarchy::Subdivide), holding at every node the area-weighted mean of
// the leaves below it. The texture only grows: it always contains the
// polygon's current element subtree, so an element re-subdivided after a
// collapse finds its values at the texture node of its place (its "texture
// sub-coordinates") and nothing is replicated. Storing the means at inner
// nodes too costs a third more than the leaves alone and makes every
// element's value a lookup instead of a sum over its texels.
//
// Three values per node: radiosity B, the unshot radiosity being shot this
// iteration (U), and the unshot radiosity being gathered for the next one
// (U'), swapped at the end of each iteration. Irradiance is never stored
// (a temporary of the push).
//
// Chunks. The polygons are cut into chunks of kPolygonsPerChunk
// consecutive ids (neighbours when the scene's ids are in spatial order,
// scene/spatial_order.h, as hrad's commands load it), and each chunk holds its polygons' textures in flat
// arrays of its own (node ids are local to the chunk; node p % S is the
// root of polygon p). A chunk is the unit that leaves memory: a
// TextureBacking (solver/texture_pager.h) may write it out (EncodeChunk,
// Evict) and gives its bytes back when it is used again. A chunk is in one
// of three states: pristine (never used: every root as built, made on
// first use from the scene), resident, or stored (in the backing only).
// Every accessor makes its chunk resident first, and a chunk made
// resident lets the backing evict others: a reference returned by an
// accessor stays valid only until the next access to another chunk (the
// solver never holds one across accesses).
// A chunk's values are copied bit for bit in and out: paging never changes
// the radiosity.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "hierarchy/hierarchy.h"

namespace hrad {

// A texture node: its chunk and its id in the chunk.
struct TexelId {
  uint32_t chunk = 0;
  uint32_t node = 0;
  bool operator==(const TexelId&) const = default;
};

// Where chunks go when they leave memory (implemented on a page store by
// solver/texture_pager.h). Its methods report failures by throwing
// TextureBackingError: a chunk that cannot be read back leaves the solve
// nothing to go on with.
class TextureBacking {
 public:
  virtual ~TextureBacking() = default;
  // The bytes last given to the backing for a stored chunk.
  virtual void Read(uint32_t chunk, std::vector<uint8_t>& bytes) = 0;
  // Called after a chunk became resident (read back or made), and after
  // chunks became resident in bulk (a checkpoint being read): the backing
  // may evict now, any chunk but `keep` (kNoChunk: none kept).
  virtual void Balance(uint32_t keep) = 0;
  static constexpr uint32_t kNoChunk = UINT32_MAX;
};

struct TextureBackingError : std::runtime_error {
  explicit TextureBackingError(const std::string& message) : std::runtime_error(message) {}
};

class RadiosityTextures {
 public:
  static constexpr uint32_t kNone = UINT32_MAX;
  static constexpr uint32_t kPolygonsPerChunk = 1024;
  static constexpr size_t kBytesPerNode = sizeof(uint32_t) + sizeof(float) + 3 * sizeof(glm::vec3);
  // Of a root's, what its chunk holds (all but the unshot value being shot,
  // which is apart: root_shot_).
  static constexpr size_t kChunkBytesPerRoot = kBytesPerNode - sizeof(glm::vec3);

  // One root node per polygon, with B = U = the polygon's emission (made
  // when its chunk is first used). `hierarchy` must outlive this.
  explicit RadiosityTextures(const Hierarchy& hierarchy);

  static TexelId Root(uint32_t polygon) { return {polygon / kPolygonsPerChunk, polygon % kPolygonsPerChunk}; }
  static TexelId Child(TexelId t, uint32_t first_child, uint32_t k) { return {t.chunk, first_child + k}; }

  // Nodes in use: the arrays' size less the blocks Prune() freed.
  size_t node_count() const;
  bool IsLeaf(TexelId t) const { return first_child(t) == kNone; }
  uint32_t first_child(TexelId t) const {
    const Chunk& c = Use(t.chunk);
    return c.first_child[c.Ix(t.node)];
  }
  TexelId Child(TexelId t, uint32_t k) const { return {t.chunk, first_child(t) + k}; }
  float area(TexelId t) const {
    const Chunk& c = Use(t.chunk);
    return c.area[c.Ix(t.node)];
  }

  // Splits a leaf into four nodes with its values (a piecewise-constant
  // refinement, exact); `areas` of the children in Subdivide()'s order.
  // Returns the first child's id in the chunk. Reuses a block that Prune()
  // freed before growing the arrays.
  uint32_t Split(TexelId t, const std::array<float, 4>& areas);
  // Frees every node below `t`, which becomes a leaf keeping its values
  // (the mean of what it held); the freed ids are reused by Split().
  void Prune(TexelId t);

  glm::vec3& radiosity(TexelId t) {
    Chunk& c = Change(t.chunk);
    return c.radiosity[c.Ix(t.node)];
  }
  glm::vec3 radiosity(TexelId t) const {
    const Chunk& c = Use(t.chunk);
    return c.radiosity[c.Ix(t.node)];
  }
  // A root's unshot radiosity is read without its chunk (see Chunk).
  glm::vec3& unshot(TexelId t) { return UnshotAt(t, parity_); }
  // Of a node past the roots, through the shot cache when there is one.
  glm::vec3 unshot(TexelId t) const {
    if (IsRootNode(t)) return root_shot_[PolygonOf(t)];
    if (shot_cache_.empty()) return Use(t.chunk).unshot[parity_][t.node - kPolygonsPerChunk];
    return CachedUnshot(t);
  }
  glm::vec3& next_unshot(TexelId t) { return UnshotAt(t, parity_ ^ 1); }

  // A leaf element's reflected light: every node of the subtree at `t`
  // gains `delta` of radiosity and has `delta` as its next unshot radiosity.
  void Reflect(TexelId t, glm::vec3 delta);
  // End of an iteration: what was gathered is what is shot next. Past the
  // roots the arrays' roles swap (every chunk at once, resident or not);
  // the roots' gathered values are copied out of their chunks: a resident
  // one in place, a stored one read from the backing into a copy that is
  // dropped (one read a stored chunk an iteration; nothing is made
  // resident, evicted or written, and no chunk's last use moves).
  void SwapUnshot();

  // Every node's radiosity, chunk by chunk in id order (free nodes too),
  // for tests that compare solves bit for bit.
  void ForEachRadiosity(const std::function<void(glm::vec3)>& fn) const;

  // Bytes held in memory: the resident chunks' arrays (capacities) and the
  // chunk table, with the pristine chunks counted as what they take once
  // made (they are made in the first traversal: a budget must count them
  // from the start).
  size_t bytes() const { return fixed_bytes() + resident_bytes_ + pristine_bytes_; }
  // What never leaves memory: the chunk table, the roots' unshot values
  // and the shot cache.
  size_t fixed_bytes() const {
    return chunks_.capacity() * sizeof(Chunk) + root_shot_bytes() + shot_cache_bytes();
  }
  // The roots' unshot values being shot.
  size_t root_shot_bytes() const { return root_shot_.capacity() * sizeof(glm::vec3); }
  // The resident chunks' arrays alone.
  size_t resident_bytes() const { return resident_bytes_; }
  // What the next Split() in chunk `chunk` would add to bytes() (its
  // arrays' growth step; 0 when a freed block or the capacity has room).
  size_t SplitGrowthBytes(uint32_t chunk) const;

  // The hierarchy moved (the textures read its scene and polygons' areas).
  void set_hierarchy(const Hierarchy& hierarchy) { hierarchy_ = &hierarchy; }
  // The solve is over: the roots' unshot values being shot are freed (12
  // bytes a polygon; a solution reads radiosity alone). unshot() of a root
  // and SwapUnshot() may not be called afterwards.
  void ReleaseRootUnshot() { root_shot_ = {}; }

  // ---- paging (solver/texture_pager.h) ----
  // The backing that stored chunks are read from; null: every chunk stays
  // in memory (then nothing may be evicted).
  void set_backing(TextureBacking* backing) { backing_ = backing; }
  // The shot cache: the unshot radiosity being shot this iteration of
  // nodes past the roots, as emitters read it, `entries` of them (rounded
  // down to a power of two; 0: none). An emitter's value is read wherever
  // its receivers are, and without the cache every such read of a chunk
  // out of memory brought the whole chunk back (SH at 6 MiB: 59% of the
  // chunks read back; doc/storage.md, "The shot cache"). Direct-mapped;
  // an entry holds while its chunk's nodes keep their values (no Split(),
  // Prune() or write through unshot()) and until SwapUnshot().
  void set_shot_cache_entries(size_t entries);
  size_t shot_cache_bytes() const {
    return shot_cache_.capacity() * sizeof(ShotEntry) + chunk_stamp_.capacity() * sizeof(uint32_t);
  }
  uint64_t shot_cache_hits() const { return shot_cache_hits_; }
  static constexpr size_t kShotEntryBytes = 24;
  uint32_t chunk_count() const { return static_cast<uint32_t>(chunks_.size()); }
  bool IsResident(uint32_t chunk) const { return chunks_[chunk].state == State::kResident; }
  // Changed since it was last encoded (a stored copy is stale or absent).
  bool IsDirty(uint32_t chunk) const { return chunks_[chunk].dirty; }
  // When the chunk was last used (a counter of uses; larger is later).
  uint64_t LastUse(uint32_t chunk) const { return chunks_[chunk].last_use; }
  size_t ChunkBytes(uint32_t chunk) const;
  // A resident chunk as bytes (what Read() must give back).
  void EncodeChunk(uint32_t chunk, std::vector<uint8_t>& out) const;
  // Frees a resident chunk's arrays; it is stored from now on. REQUIRES:
  // the backing holds its bytes as they are now (written since it last
  // changed, or read back and unchanged: !IsDirty()).
  void Evict(uint32_t chunk);
  // Makes every chunk resident and drops the backing (the solve is over;
  // the output reads every polygon).
  void LoadAll();
  // Chunk reads and evictions over the solve.
  uint64_t chunks_loaded() const { return chunks_loaded_; }
  uint64_t chunks_evicted() const { return chunks_evicted_; }

  // Every chunk, for checkpoints (util/state_archive.h); stored chunks are
  // read from the backing to be written, and not made resident.
  template <class Ar>
  void Archive(Ar& ar);

 private:
  enum class State : uint8_t { kPristine, kResident, kStored };
  // A chunk's arrays: its polygons' roots (ids below kPolygonsPerChunk;
  // a last chunk has fewer), then the nodes of their subdivision, whose
  // ids start at kPolygonsPerChunk (so that an id tells a root at once).
  // The unshot values the roots shoot are not here but in root_shot_,
  // always in memory (12 bytes a polygon): an emitter's unshot radiosity is
  // read wherever its receivers are, while the rest of a texture is used
  // where the traversal is, and measured, the emitters' reads alone made
  // the chunks of a hall go in and out of memory about 25 times each an
  // iteration. What a root gathers for the next shot is written only where
  // the traversal is (at the root), so it is here, in root_next, and
  // copied out at SwapUnshot(). The unshot arrays hold node
  // kPolygonsPerChunk + i at i.
  struct Chunk {
    uint32_t roots = 0;  // its polygons
    State state = State::kPristine;
    bool dirty = false;
    uint32_t nodes_in_use = 0;  // kept when the arrays leave
    uint64_t last_use = 0;
    std::vector<uint32_t> first_child;
    std::vector<float> area;
    std::vector<glm::vec3> radiosity;
    std::array<std::vector<glm::vec3>, 2> unshot;  // [parity_]: U, [parity_ ^ 1]: U' (nodes past the roots)
    std::vector<glm::vec3> root_next;              // U' of the roots (U is root_shot_)
    std::vector<uint32_t> free_blocks;             // first ids of blocks of four that Prune() freed
    template <class Ar>
    void ArchiveArrays(Ar& ar);
    size_t ArrayBytes() const;
    // Where node `id` is in the arrays, and the id the next node gets.
    uint32_t Ix(uint32_t id) const { return id < kPolygonsPerChunk ? id : roots + (id - kPolygonsPerChunk); }
    uint32_t NextId() const { return kPolygonsPerChunk + static_cast<uint32_t>(first_child.size()) - roots; }
  };

  static Chunk EmptyChunk(uint32_t roots) {
    Chunk c;
    c.roots = roots;
    return c;
  }
  // The chunk, resident (made or read back if it was not), its use noted.
  Chunk& Use(uint32_t chunk) const;
  Chunk& Change(uint32_t chunk) {
    Chunk& c = Use(chunk);
    c.dirty = true;
    return c;
  }
  static bool IsRootNode(TexelId t) { return t.node < kPolygonsPerChunk; }
  static uint32_t PolygonOf(TexelId t) { return t.chunk * kPolygonsPerChunk + t.node; }
  glm::vec3& UnshotAt(TexelId t, uint32_t which) {
    if (IsRootNode(t)) return which == parity_ ? root_shot_[PolygonOf(t)] : Change(t.chunk).root_next[t.node];
    if (which == parity_) Invalidate(t.chunk);
    return Change(t.chunk).unshot[which][t.node - kPolygonsPerChunk];
  }
  // The shot cache's entries: valid while their stamp is at least both the
  // stamp of the last SwapUnshot() and their chunk's (set when its nodes'
  // values may have changed).
  struct ShotEntry {
    uint32_t chunk = kNone, node = 0, stamp = 0;
    glm::vec3 unshot{0.f};
  };
  static_assert(sizeof(ShotEntry) == kShotEntryBytes);
  glm::vec3 CachedUnshot(TexelId t) const;
  void Invalidate(uint32_t chunk) {
    if (!shot_cache_.empty()) chunk_stamp_[chunk] = NextStamp();
  }
  uint32_t NextStamp();
  void MakePristine(uint32_t chunk, Chunk& c) const;
  uint32_t PolygonsIn(uint32_t chunk) const;
  // Its roots and the subdivision nodes not freed.
  uint32_t NodesInUse(uint32_t chunk, const Chunk& c) const {
    (void)chunk;
    return static_cast<uint32_t>(c.first_child.size() - 4 * c.free_blocks.size());
  }
  size_t PristineBytes(uint32_t chunk) const { return chunks_[chunk].roots * kChunkBytesPerRoot; }
  void Decode(uint32_t chunk, std::span<const uint8_t> bytes, Chunk& c) const;
  void PruneIn(Chunk& c, uint32_t node);
  void ReflectIn(Chunk& c, uint32_t node, glm::vec3 delta);

  const Hierarchy* hierarchy_;
  // Mutable: a const read of a chunk that is not resident makes it so.
  mutable std::vector<Chunk> chunks_;
  mutable uint64_t clock_ = 0;
  mutable uint64_t chunks_loaded_ = 0;
  mutable size_t resident_bytes_ = 0;  // the resident chunks' ArrayBytes()
  mutable size_t pristine_bytes_ = 0;  // what the pristine chunks will take when made
  uint64_t chunks_evicted_ = 0;
  uint32_t parity_ = 0;
  std::vector<glm::vec3> root_shot_;  // per polygon: the root's U (its U' is its chunk's root_next)
  TextureBacking* backing_ = nullptr;
  bool balancing_ = true;  // false: chunks made resident do not let others leave
  mutable std::vector<uint8_t> scratch_;
  mutable std::vector<ShotEntry> shot_cache_;
  std::vector<uint32_t> chunk_stamp_;  // per chunk (apart: Evict() remakes a chunk's entry)
  uint32_t stamp_ = 1, shot_stamp_ = 1;
  uint32_t shot_shift_ = 64;  // 64 - log2(shot_cache_.size())
  mutable uint64_t shot_cache_hits_ = 0;
};

template <class Ar>
void RadiosityTextures::Chunk::ArchiveArrays(Ar& ar) {
  ar.Vector(first_child);
  ar.Vector(area);
  ar.Vector(radiosity);
  ar.Vector(unshot[0]);
  ar.Vector(unshot[1]);
  ar.Vector(root_next);
  ar.Vector(free_blocks);
  if constexpr (Ar::kLoading) {
    const size_t n = first_child.size();
    const size_t past = n - std::min<size_t>(n, roots);
    bool ok = n >= roots && area.size() == n && radiosity.size() == n && unshot[0].size() == past &&
              unshot[1].size() == past && root_next.size() == roots;
    // A child block's id: past the roots, and its four nodes inside.
    auto block = [&](uint32_t f) { return f >= kPolygonsPerChunk && f - kPolygonsPerChunk + 4 <= past; };
    for (uint32_t f : first_child) ok = ok && (f == kNone || block(f));
    for (uint32_t f : free_blocks) ok = ok && block(f);
    if (!ok) ar.Fail("a radiosity texture chunk's arrays do not agree");
  }
}

template <class Ar>
void RadiosityTextures::Archive(Ar& ar) {
  ar.Tag(0x54455833u);  // "TEX3"
  uint32_t count = chunk_count(), parity = parity_;
  ar(count);
  ar(parity);
  ar.Vector(root_shot_);
  if constexpr (Ar::kLoading) {
    const size_t polygons = hierarchy_->scene().polygon_count();
    if (count != chunks_.size() || parity > 1 || root_shot_.size() != polygons) {
      ar.Fail("the radiosity textures do not match the scene");
      return;
    }
    parity_ = parity;
    shot_stamp_ = NextStamp();  // every chunk's values are new
  }
  for (uint32_t i = 0; i < count && ar.status().ok(); ++i) {
    Chunk& c = chunks_[i];
    uint8_t state = static_cast<uint8_t>(c.state == State::kPristine ? State::kPristine : State::kResident);
    ar(state);
    if constexpr (Ar::kLoading) {
      if (state != static_cast<uint8_t>(State::kPristine) && state != static_cast<uint8_t>(State::kResident)) {
        ar.Fail("a radiosity texture chunk has an unknown state");
        return;
      }
      if (c.state == State::kPristine) pristine_bytes_ -= PristineBytes(i);
      if (c.state == State::kResident) resident_bytes_ -= c.ArrayBytes();
      c = EmptyChunk(c.roots);
      if (state == static_cast<uint8_t>(State::kPristine)) {
        pristine_bytes_ += PristineBytes(i);
        continue;
      }
      c.ArchiveArrays(ar);
      c.nodes_in_use = NodesInUse(i, c);
      resident_bytes_ += c.ArrayBytes();
      c.state = State::kResident;
      c.dirty = true;
      c.last_use = ++clock_;
      if (backing_ && (i + 1) % 64 == 0) backing_->Balance(TextureBacking::kNoChunk);
    } else {
      if (c.state == State::kPristine) continue;
      if (c.state == State::kResident) {
        c.ArchiveArrays(ar);
      } else {
        Chunk copy = EmptyChunk(c.roots);  // read, written, dropped: the chunk stays stored
        backing_->Read(i, scratch_);
        Decode(i, scratch_, copy);
        copy.ArchiveArrays(ar);
      }
    }
  }
  if constexpr (Ar::kLoading) {
    if (backing_ && ar.status().ok()) backing_->Balance(TextureBacking::kNoChunk);
  }
}

}  // namespace hrad
