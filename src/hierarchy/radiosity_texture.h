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
// Node p < polygon_count() is the root of polygon p's texture. Three values
// per node: radiosity B, the unshot radiosity being shot this iteration (U),
// and the unshot radiosity being gathered for the next one (U'), swapped
// at the end of each iteration. Irradiance is never stored (a temporary of
// the push). Nodes are addressed by 32-bit ids and held in flat arrays, so
// that a polygon's texture can be written out whole.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "hierarchy/hierarchy.h"

namespace hrad {

class RadiosityTextures {
 public:
  static constexpr uint32_t kNone = UINT32_MAX;

  // One root node per polygon, with B = U = the polygon's emission.
  explicit RadiosityTextures(const Hierarchy& hierarchy);

  // Nodes in use: the arrays' size less the blocks Prune() freed.
  size_t node_count() const { return first_child_.size() - 4 * free_blocks_.size(); }
  bool IsLeaf(uint32_t node) const { return first_child_[node] == kNone; }
  uint32_t first_child(uint32_t node) const { return first_child_[node]; }
  float area(uint32_t node) const { return area_[node]; }

  // Splits a leaf into four nodes with its values (a piecewise-constant
  // refinement, exact); `areas` of the children in Subdivide()'s order.
  // Returns the first child's id. Reuses a block that Prune() freed before
  // growing the arrays.
  uint32_t Split(uint32_t node, const std::array<float, 4>& areas);
  // Frees every node below `node`, which becomes a leaf keeping its values
  // (the mean of what it held); the freed ids are reused by Split().
  void Prune(uint32_t node);

  glm::vec3& radiosity(uint32_t node) { return radiosity_[node]; }
  glm::vec3 radiosity(uint32_t node) const { return radiosity_[node]; }
  glm::vec3& unshot(uint32_t node) { return unshot_[node]; }
  glm::vec3 unshot(uint32_t node) const { return unshot_[node]; }
  glm::vec3& next_unshot(uint32_t node) { return next_unshot_[node]; }

  // A leaf element's reflected light: every node of the subtree at `node`
  // gains `delta` of radiosity and has `delta` as its next unshot radiosity.
  void Reflect(uint32_t node, glm::vec3 delta);
  // End of an iteration: what was gathered is what is shot next.
  void SwapUnshot() { unshot_.swap(next_unshot_); }

  // Bytes of the node arrays, from capacities.
  size_t bytes() const;
  // Every array, for checkpoints (util/state_archive.h).
  template <class Ar>
  void Archive(Ar& ar) {
    ar.Tag(0x54455854u);  // "TEXT"
    ar.Vector(first_child_);
    ar.Vector(area_);
    ar.Vector(radiosity_);
    ar.Vector(unshot_);
    ar.Vector(next_unshot_);
    ar.Vector(free_blocks_);
    if constexpr (Ar::kLoading) {
      const size_t n = first_child_.size();
      if (area_.size() != n || radiosity_.size() != n || unshot_.size() != n || next_unshot_.size() != n)
        ar.Fail("the radiosity textures' arrays differ in size");
    }
  }
  // What the next Split() would add to bytes() (its arrays' growth step; 0
  // when a freed block or the capacity has room).
  size_t SplitGrowthBytes() const;
  static constexpr size_t kBytesPerNode = sizeof(uint32_t) + sizeof(float) + 3 * sizeof(glm::vec3);

 private:
  std::vector<uint32_t> first_child_;
  std::vector<float> area_;
  std::vector<glm::vec3> radiosity_, unshot_, next_unshot_;
  std::vector<uint32_t> free_blocks_;  // first ids of blocks of four that Prune() freed
};

}  // namespace hrad
