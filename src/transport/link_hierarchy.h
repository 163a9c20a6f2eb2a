// The line-space (link) hierarchy of the shooting solver (the paper's
// section 4.2): a tree of directed links from the root cluster's self-link.
// A link with stored children is passive (its transfer happens through the
// children; it keeps its coefficient, computed from theirs); a stored link
// without children is active. Links are addressed by 32-bit ids in one pool
// with a free list, each naming its first child and next sibling, so that a
// branch can be written out whole.
#pragma once

#include <cstdint>
#include <vector>

#include "hierarchy/hierarchy.h"
#include "util/block_vector.h"

namespace hrad {

inline constexpr uint32_t kNoLink = 0x3FFFFFFFu;  // ids are 30 bits: two flags share the sibling word

// 24 bytes: two node ids, the coefficient without visibility, the
// visibility, the first child, the next sibling and two flags.
struct HierLink {
  NodeId receiver;
  NodeId emitter;  // receiver == emitter: a cluster's self-link
  // Irradiance at the receiver per unit radiosity of the emitter, without
  // visibility (conventions of Link::unoccluded); for a self-link the mean
  // irradiance over the cluster's surfaces.
  float unoccluded = 0.f;
  float visibility = 1.f;
  uint32_t first_child = kNoLink;

  uint32_t next_sibling() const { return sibling_ & kNoLink; }
  void set_next_sibling(uint32_t id) { sibling_ = (sibling_ & ~kNoLink) | id; }
  // The coefficient's model does not hold at this distance (Transfer::must_refine).
  bool must_refine() const { return (sibling_ & kMustRefine) != 0; }
  void set_must_refine(bool on) { sibling_ = on ? (sibling_ | kMustRefine) : (sibling_ & ~kMustRefine); }
  // The ends overlap (the point model does not hold), but the coefficient
  // was measured from the link's children: it is the true mean, with no
  // direction (gathered at a cluster, it lights the cluster's surfaces
  // alike). Never set together with must_refine.
  bool overlap_measured() const { return (sibling_ & kOverlapMeasured) != 0; }
  void set_overlap_measured(bool on) {
    sibling_ = on ? (sibling_ | kOverlapMeasured) : (sibling_ & ~kOverlapMeasured);
  }
  float coefficient() const { return unoccluded * visibility; }
  bool is_self() const { return receiver == emitter; }

 private:
  static constexpr uint32_t kMustRefine = 0x80000000u;
  static constexpr uint32_t kOverlapMeasured = 0x40000000u;
  uint32_t sibling_ = kNoLink;
};
static_assert(sizeof(HierLink) == 24, "links are the solver's bulk: keep them small");

class LinkPool {
 public:
  // Returns the new link's id (a freed slot first). Grows by an eighth,
  // all its arrays in step (the capacity is what a budget holds).
  uint32_t Allocate(const HierLink& link);
  void Free(uint32_t id);
  HierLink& operator[](uint32_t id) { return links_[id]; }
  const HierLink& operator[](uint32_t id) const { return links_[id]; }
  bool is_free(uint32_t id) const { return free_flag_[id] != 0; }
  size_t slot_count() const { return links_.size(); }  // ids are below this
  size_t capacity() const { return links_.capacity(); }
  size_t live() const { return links_.size() - free_.size(); }
  size_t bytes() const {
    return links_.capacity() * sizeof(HierLink) + free_.capacity() * sizeof(uint32_t) + free_flag_.capacity();
  }

  // The pool, for checkpoints (util/state_archive.h).
  template <class Ar>
  void Archive(Ar& ar) {
    ar.Tag(0x4C494E4Bu);  // "LINK"
    ar.Vector(links_);
    ar.Vector(free_);
    ar.Vector(free_flag_);
    if constexpr (Ar::kLoading) {
      if (free_flag_.size() != links_.size()) ar.Fail("the link pool's free flags do not match its links");
    }
  }

 private:
  // In blocks (util/block_vector.h): the pool grows without a copy.
  BlockVector<HierLink> links_;
  BlockVector<uint32_t> free_;
  BlockVector<uint8_t> free_flag_;
};

}  // namespace hrad
