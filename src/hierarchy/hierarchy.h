// The element hierarchy: clusters over all input polygons under one root,
// input polygons as surface elements, and their regular subdivision.
//
// Nodes live in two pools addressed by 32-bit ids (NodeId): clusters and
// surface elements. Element i < polygon_count() is input polygon i; its
// subdivision appends four children at a time. A node's geometry is derived
// on demand from the scene (an element stores only where it lies in the
// parameter square of its polygon), so the pools stay small and can later be
// written out whole. An input polygon's element is implicit (polygon i,
// the whole square): it stores only its first child and its area, 8 bytes
// against 28, because a hall has millions of polygons and most of them are
// never subdivided. Radiosity and other solver state live in arrays the
// solver owns, indexed by the same ids.
//
//   quad:     P(u,v) = (1-u)(1-v) p0 + u(1-v) p1 + uv p2 + (1-u)v p3
//   triangle: P(u,v) = p0 + u (p1 - p0) + v (p2 - p0)
// An element covers the parameter square [u,u+s]x[v,v+s] of a quad, or the
// parameter triangle (u,v) (u+s,v) (u,v+s) of a triangle; a "flipped"
// triangle element (the middle child) covers (u,v) (u-s,v) (u,v-s).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "hrad/scene.h"
#include "util/block_vector.h"
#include "util/random.h"

namespace hrad {

// A node: a cluster or a surface element. The top bit says which.
class NodeId {
 public:
  static constexpr uint32_t kClusterBit = 0x80000000u;
  constexpr NodeId() = default;
  static constexpr NodeId Cluster(uint32_t i) { return NodeId(i | kClusterBit); }
  static constexpr NodeId Element(uint32_t i) { return NodeId(i); }
  constexpr bool is_cluster() const { return (raw_ & kClusterBit) != 0; }
  constexpr uint32_t index() const { return raw_ & ~kClusterBit; }
  constexpr uint32_t raw() const { return raw_; }
  constexpr bool operator==(const NodeId&) const = default;

 private:
  explicit constexpr NodeId(uint32_t raw) : raw_(raw) {}
  uint32_t raw_ = 0;
};

inline constexpr uint32_t kNoChild = UINT32_MAX;

struct ClusterNode {
  glm::vec3 lo, hi;          // bounds
  glm::vec3 rho_area;        // sum of reflectance * area over contained polygons
  float area;                // total area of contained polygons
  uint32_t first_child;      // into Hierarchy::cluster_children()
  uint32_t child_count;      // 0: an empty cluster (no polygons, no samples)
  // Its samples are drawn on demand (Hierarchy::Samples): every cluster but
  // an empty one has samples_per_cluster of them.
};

// Where a cluster's representative point lies: on `polygon`, at parameter
// (a, b) (Hierarchy::PointOnPolygon).
struct SamplePlace {
  uint32_t polygon;
  float a, b;
};

// A cluster's representative point and the front normal of its polygon.
struct ClusterSample {
  glm::vec3 point;
  glm::vec3 normal;
};

struct ElementNode {
  uint32_t polygon;
  uint32_t first_child = kNoChild;  // four consecutive elements, or kNoChild
  float u = 0.f, v = 0.f, s = 1.f;  // place in the polygon's parameter domain
  uint32_t flags = 0;               // kFlipped
  static constexpr uint32_t kFlipped = 1;
};

struct HierarchyOptions {
  uint32_t max_polygons_per_leaf_cluster = 8;
  // Representative points per cluster (on its polygons, area-weighted), used
  // as visibility sample ends for links to the cluster.
  uint32_t samples_per_cluster = 8;
  uint64_t seed = 1;
  // ProjectedArea by each cluster's orientation (12 bytes a cluster, the
  // sum of its polygons' area-weighted normals) rather than A/4 from every
  // direction (the isotropic model; see ProjectedArea).
  bool directional_clusters = false;
  // Normal() from a table of the polygons' unit normals (12 bytes a
  // polygon) instead of from their corners at each call: on SH's default
  // solve the corners' Newell sum was 5.5% of the standard solver's time,
  // called a few times for each link evaluated. Bit for bit the same.
  bool cached_normals = false;
};

class Hierarchy {
 public:
  // Builds the clusters over every polygon of `scene` (top-down median splits
  // of polygon centroids along the longest axis). `scene` must outlive this.
  Hierarchy(const Scene& scene, const HierarchyOptions& options = {});

  const Scene& scene() const { return *scene_; }
  NodeId root() const { return NodeId::Cluster(0); }
  size_t cluster_count() const { return clusters_.size(); }
  size_t element_count() const { return root_child_.size() + elements_.size(); }
  const ClusterNode& cluster(uint32_t i) const { return clusters_[i]; }
  // By value: an input polygon's element is made on the fly.
  ElementNode element(uint32_t i) const {
    if (i < root_child_.size()) return ElementNode{.polygon = i, .first_child = root_child_[i]};
    return elements_[i - root_child_.size()];
  }
  uint32_t first_child(uint32_t i) const {
    return i < root_child_.size() ? root_child_[i] : elements_[i - root_child_.size()].first_child;
  }
  uint32_t polygon_of(uint32_t i) const { return i < root_child_.size() ? i : elements_[i - root_child_.size()].polygon; }
  std::span<const NodeId> children(const ClusterNode& c) const {
    return {cluster_children_.data() + c.first_child, c.child_count};
  }
  // A cluster's representative points (HierarchyOptions::samples_per_cluster
  // of them) are not stored: sample k is the polygon at (k + u) / n of the
  // cluster's area, its polygons taken in the tree's order (a stratified
  // draw by area, found by descending the tree on the children's areas),
  // at parameters drawn on it; u and the parameters come from the
  // cluster's own random stream (seed, cluster index), so that every read
  // makes the same floats. Storing the drawn polygons took 32 bytes a
  // cluster, 13 bytes an input polygon in the halls (0.4 clusters a
  // polygon); the descent costs one step a level of the tree.
  uint32_t sample_count(uint32_t cluster) const {
    return clusters_[cluster].child_count > 0 ? samples_per_cluster_ : 0;
  }
  // Sample k (< sample_count) of cluster `cluster`: its place, its point.
  SamplePlace SamplePlaceOf(uint32_t cluster, uint32_t k) const;
  ClusterSample Sample(uint32_t cluster, uint32_t k) const;
  // Samples 0, 1, ... of `cluster` into `out` (one pass over the draws, for
  // readers of all of them); returns how many: min(sample_count, out.size()).
  uint32_t Samples(uint32_t cluster, std::span<ClusterSample> out) const;
  // The same samples' places (their polygons), one pass over the draws.
  uint32_t SamplePlaces(uint32_t cluster, std::span<SamplePlace> out) const;
  // A number no other Hierarchy of this process has (copies share it: the
  // clusters and their samples never change after construction), for
  // caches of what the clusters make (ClusterSampleCache).
  uint64_t instance() const { return instance_; }

  // The leaf cluster that holds a node: the cluster itself, or for an
  // element the leaf cluster of its polygon.
  uint32_t ClusterOf(NodeId node) const {
    return node.is_cluster() ? node.index() : polygon_cluster_[polygon_of(node.index())];
  }
  // The smallest cluster that holds both nodes: where a link between them
  // lives, whose power is the scale of what the link may get wrong
  // (scale-invariant refinement, doc/solver.md). About the tree's depth in
  // steps: the clusters are numbered in pre-order, so a cluster's subtree
  // is the range of indices up to its next sibling's.
  uint32_t CommonCluster(NodeId a, NodeId b) const;

  // Splits a leaf element into four; returns the first child's index.
  // Invalidates references into the element pool. Reuses a block of four
  // that Collapse() freed before growing the pool.
  uint32_t Subdivide(uint32_t element);
  // Frees the subdivision below `element` (every descendant), which becomes
  // a leaf again; the freed ids are reused by later Subdivide() calls.
  // REQUIRES: nothing refers to the descendants any more.
  void Collapse(uint32_t element);
  bool IsLeaf(uint32_t element) const { return first_child(element) == kNoChild; }
  // Elements in use: the pool's size less the freed blocks.
  size_t live_element_count() const { return element_count() - 4 * free_blocks_.size(); }
  // Where child k (0..3) of an element lies, in the order Subdivide() makes
  // them (quads: (u,v) (u+h,v) (u+h,v+h) (u,v+h); triangles: three corners
  // keeping the orientation, the middle one flipped).
  static ElementNode ChildPlacement(const ElementNode& parent, uint32_t k, bool quad);
  // Which child (0..3) of an element placed at `parent` holds parameter (u, v).
  static uint32_t ChildAt(const ElementNode& parent, bool quad, float u, float v);
  // The corners' parameters of an element placed at `placement` (4 for a
  // quad, 3 for a triangle), in Corners()' order.
  static void PlacementParams(const ElementNode& placement, bool quad, std::vector<glm::vec2>& out);
  // Corners of an element given by its placement (3 or 4 of the array used).
  int PlacementCorners(const ElementNode& placement, std::array<glm::vec3, 4>& out) const;
  // A key of an element's place (polygon, u, v, s, flags), the same for
  // the same place whatever id the pool gave it: seeds visibility samples so
  // that an element made again after a Collapse() draws the same rays.
  uint64_t PlaceKey(uint32_t element) const;

  // World-space corners of an element (3 or 4 of the array are used).
  int Corners(uint32_t element, std::array<glm::vec3, 4>& out) const;
  float Area(uint32_t element) const { return element_area_[element]; }  // exact for planar polygons
  glm::vec3 Normal(uint32_t element) const;   // the input polygon's normal
  glm::vec3 Center(NodeId node) const;
  float Radius(NodeId node) const;            // half the bounds' diagonal / element diameter
  float NodeArea(NodeId node) const;
  glm::vec3 Reflectance(NodeId node) const;   // area-weighted for clusters
  // The area of a cluster's polygons projected on the plane normal to the
  // unit direction `w`, fronts only (sum of A_i max(0, n_i . w)). Isotropic
  // (the default): A/4, its mean over all directions. Directional
  // (HierarchyOptions::directional_clusters): modelled from two sums, a
  // flat cluster's (A n) exactly, A/4 for one whose normals cancel, and in
  // between the part of the area whose normals cancel at A/4 plus the rest
  // as flat: (A - |N|)/4 + max(0, N . w), N = sum of A_i n_i; its mean over
  // all directions is A/4 too.
  float ProjectedArea(uint32_t cluster, glm::vec3 w) const;
  // Whether ProjectedArea depends on the direction (HierarchyOptions::directional_clusters).
  bool directional_clusters() const { return !cluster_normal_area_.empty(); }

  // The world position of parameter (u, v) of a polygon.
  glm::vec3 PointOnPolygon(uint32_t polygon, float u, float v) const;
  // The parameter (u, v) of the point of `polygon` nearest to `point`
  // (inverse of PointOnPolygon; clamped to the polygon's domain).
  glm::vec2 ParamAt(uint32_t polygon, glm::vec3 point) const;
  // The leaf element of `polygon` containing parameter (u, v).
  uint32_t LeafAt(uint32_t polygon, float u, float v) const;

  // Bytes held by each pool, from capacities.
  size_t cluster_bytes() const;
  size_t element_bytes() const;
  // What the next Subdivide() would add to element_bytes() (the pool's
  // growth step; 0 when a freed block or the capacity has room).
  size_t SubdivideGrowthBytes() const;
  // The element pool's bytes for the input polygons alone (a first child
  // and an area each), part of element_bytes().
  // The subdivision (what the solve changes; the clusters are made again
  // from the scene and the seed), for checkpoints (util/state_archive.h).
  template <class Ar>
  void Archive(Ar& ar) {
    ar.Tag(0x48494552u);  // "HIER"
    ar.Vector(root_child_);
    ar.Vector(elements_);
    ar.Vector(element_area_);
    ar.Vector(free_blocks_);
    if constexpr (Ar::kLoading) {
      const size_t n = root_child_.size() + elements_.size();
      bool ok = root_child_.size() == scene_->polygon_count() && element_area_.size() == n;
      for (uint32_t first : root_child_) ok = ok && (first == kNoChild || first + 4 <= n);
      for (size_t i = 0; i < elements_.size(); ++i) {
        const ElementNode& e = elements_[i];
        ok = ok && e.polygon < root_child_.size() && (e.first_child == kNoChild || e.first_child + 4 <= n);
      }
      for (uint32_t first : free_blocks_) ok = ok && first + 4 <= n;
      if (!ok) ar.Fail("the element hierarchy does not match the scene");
    }
  }

  size_t polygon_element_bytes() const { return scene_->polygon_count() * (sizeof(uint32_t) + sizeof(float)); }

  // The solve is over: frees the clusters (a solution reads its leaves
  // through the elements, never the clusters: 41 to 61 bytes a polygon in
  // the halls, freed before the output builds a visibility structure of its
  // own). Afterwards only the element methods may be called.
  void ReleaseClusters();
  // Also frees the subdivision: every input polygon is a leaf element
  // again, its area kept (a shooting solve's textures hold what the
  // subdivision held, so that its solution needs the polygons alone).
  void ReleaseSubdivision();

 private:
  uint32_t BuildClusters(std::span<uint32_t> polygons, const std::vector<glm::vec3>& centroids,
                         const HierarchyOptions& options);
  // The polygon below `cluster` at `target` of its area (0 <= target; past
  // the area, the last polygon), its polygons in the tree's order.
  uint32_t PolygonAtArea(uint32_t cluster, double target) const;
  // Sample k of `cluster`, drawn from `rng` at sample k's place in the
  // cluster's stream (kDrawsPerSample draws).
  SamplePlace DrawSample(uint32_t cluster, uint32_t k, Rng& rng) const;

  const Scene* scene_;
  std::vector<ClusterNode> clusters_;
  std::vector<NodeId> cluster_children_;
  std::vector<uint32_t> polygon_cluster_;  // per input polygon: the leaf cluster holding it
  // Per cluster, the sum of its polygons' area-weighted unit normals
  // (HierarchyOptions::directional_clusters; empty otherwise).
  std::vector<glm::vec3> cluster_normal_area_;
  // Per input polygon, its unit normal (HierarchyOptions::cached_normals; empty otherwise).
  std::vector<glm::vec3> polygon_normal_;
  uint64_t instance_ = 0;                  // instance()
  uint64_t sample_seed_ = 0;               // HierarchyOptions::seed, for the samples' draws
  uint32_t samples_per_cluster_ = 0;       // HierarchyOptions::samples_per_cluster
  void set_first_child(uint32_t element, uint32_t first);
  ElementNode& subdivided(uint32_t element) { return elements_[element - root_child_.size()]; }

  std::vector<uint32_t> root_child_;  // per input polygon: its element's first child
  BlockVector<ElementNode> elements_;  // the elements past the input polygons (id - polygon_count())
  BlockVector<float> element_area_;  // area of each element (every id), cached (read in every gather)
  std::vector<uint32_t> free_blocks_;  // first ids of blocks of four freed by Collapse()
};

}  // namespace hrad
