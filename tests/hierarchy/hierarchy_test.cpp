#include <array>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "geometry/polygon.h"
#include "hierarchy/hierarchy.h"
#include "util/random.h"

namespace hrad {
namespace {

// A grid of n x n unit quads on the floor plus one triangle per cell above it.
Scene Grid(int n) {
  Scene s;
  uint32_t m = s.AddMaterial({"grey", glm::vec3(0.25f, 0.5f, 0.75f), glm::vec3(0.f)});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      float x = static_cast<float>(i), z = static_cast<float>(j);
      uint32_t a = s.AddVertex({x, 0, z}), b = s.AddVertex({x, 0, z + 1}), c = s.AddVertex({x + 1, 0, z + 1}),
               d = s.AddVertex({x + 1, 0, z});
      s.AddQuad(a, b, c, d, m);
      uint32_t e = s.AddVertex({x, 1, z}), f = s.AddVertex({x + 1, 1, z}), g = s.AddVertex({x, 1, z + 1});
      s.AddTriangle(e, f, g, m);
    }
  return s;
}

// Collects the polygons below a node.
void CollectPolygons(const Hierarchy& h, NodeId node, std::multiset<uint32_t>& out) {
  if (!node.is_cluster()) {
    out.insert(h.element(node.index()).polygon);
    return;
  }
  for (NodeId c : h.children(h.cluster(node.index()))) CollectPolygons(h, c, out);
}

TEST(HierarchyTest, ClustersCoverEveryPolygonOnceWithConsistentTotals) {
  Scene s = Grid(10);
  Hierarchy h(s);
  std::multiset<uint32_t> polys;
  CollectPolygons(h, h.root(), polys);
  ASSERT_EQ(polys.size(), s.polygon_count());
  EXPECT_EQ(std::set<uint32_t>(polys.begin(), polys.end()).size(), s.polygon_count());
  const ClusterNode& root = h.cluster(0);
  EXPECT_NEAR(root.area, 100.f + 50.f, 1e-3f);
  EXPECT_NEAR(h.Reflectance(h.root()).z, 0.75f, 1e-5f);
  EXPECT_EQ(root.lo, glm::vec3(0, 0, 0));
  EXPECT_EQ(root.hi, glm::vec3(10, 1, 10));
  // Every cluster's area is the sum of its children's, and bounds nest.
  for (uint32_t c = 0; c < h.cluster_count(); ++c) {
    const ClusterNode& cl = h.cluster(c);
    float sum = 0.f;
    for (NodeId child : h.children(cl)) {
      sum += h.NodeArea(child);
      if (child.is_cluster()) {
        EXPECT_TRUE(glm::all(glm::greaterThanEqual(h.cluster(child.index()).lo, cl.lo)));
        EXPECT_TRUE(glm::all(glm::lessThanEqual(h.cluster(child.index()).hi, cl.hi)));
      }
    }
    EXPECT_NEAR(sum, cl.area, 1e-3f * cl.area);
    EXPECT_LE(cl.child_count, 8u);
    for (uint32_t k = 0; k < h.sample_count(c); ++k) {
      const glm::vec3 p = h.Sample(c, k).point;
      EXPECT_TRUE(glm::all(glm::greaterThanEqual(p, cl.lo - 1e-5f)));
      EXPECT_TRUE(glm::all(glm::lessThanEqual(p, cl.hi + 1e-5f)));
    }
  }
}

TEST(HierarchyTest, SubdivisionPreservesAreaAndLocatesLeaves) {
  Scene s = Grid(1);  // polygon 0 a quad, polygon 1 a triangle
  Hierarchy h(s);
  for (uint32_t poly : {0u, 1u}) {
    // Three levels everywhere: 64 leaves.
    std::vector<uint32_t> level{poly};
    for (int depth = 0; depth < 3; ++depth) {
      std::vector<uint32_t> next;
      for (uint32_t e : level) {
        uint32_t c = h.Subdivide(e);
        for (uint32_t k = 0; k < 4; ++k) next.push_back(c + k);
      }
      level = next;
    }
    double area = 0.0;
    for (uint32_t e : level) {
      area += static_cast<double>(h.Area(e));
      EXPECT_NEAR(h.Area(e), h.Area(poly) / 64.f, 1e-5f);
      EXPECT_GT(glm::dot(h.Normal(e), h.Normal(poly)), 0.999f);
    }
    EXPECT_NEAR(area, h.Area(poly), 1e-5);
    // Each leaf's own centre maps back to that leaf.
    for (uint32_t e : level) {
      const ElementNode& el = h.element(e);
      float d = (el.flags & ElementNode::kFlipped) ? -el.s : el.s;
      float cu = s.IsQuad(poly) ? el.u + 0.5f * el.s : el.u + d / 3.f;
      float cv = s.IsQuad(poly) ? el.v + 0.5f * el.s : el.v + d / 3.f;
      EXPECT_EQ(h.LeafAt(poly, cu, cv), e) << "polygon " << poly;
    }
  }
}

TEST(HierarchyTest, SubdividedTriangleCornersMatchThePolygon) {
  Scene s = Grid(1);
  Hierarchy h(s);
  uint32_t c = h.Subdivide(1);
  std::array<glm::vec3, 4> mid;
  ASSERT_EQ(h.Corners(c + 3, mid), 3);
  // The middle child's corners are the edge midpoints of the triangle.
  std::array<glm::vec3, 4> tri;
  h.Corners(1, tri);
  std::set<std::tuple<float, float, float>> want{
      {(tri[0].x + tri[1].x) / 2, (tri[0].y + tri[1].y) / 2, (tri[0].z + tri[1].z) / 2},
      {(tri[1].x + tri[2].x) / 2, (tri[1].y + tri[2].y) / 2, (tri[1].z + tri[2].z) / 2},
      {(tri[0].x + tri[2].x) / 2, (tri[0].y + tri[2].y) / 2, (tri[0].z + tri[2].z) / 2}};
  std::set<std::tuple<float, float, float>> got;
  for (int i = 0; i < 3; ++i) got.insert({mid[static_cast<size_t>(i)].x, mid[static_cast<size_t>(i)].y, mid[static_cast<size_t>(i)].z});
  EXPECT_EQ(got, want);
}

// An input polygon's element is implicit: 8 bytes (first child, area), the
// subdivided ones a node and an area each (28 bytes), and the growth step.
// The implicit elements of input polygons read as stored ones: polygon p,
// the whole parameter square; subdividing, collapsing and subdividing
// again (the freed block reused) keep first_child and the leaves' places.
TEST(HierarchyTest, InputPolygonElementsAreImplicitButBehaveAsStored) {
  Scene s = Grid(3);
  Hierarchy h(s);
  for (uint32_t p = 0; p < s.polygon_count(); ++p) {
    const ElementNode e = h.element(p);
    EXPECT_EQ(e.polygon, p);
    EXPECT_EQ(h.polygon_of(p), p);
    EXPECT_EQ(e.u, 0.f);
    EXPECT_EQ(e.v, 0.f);
    EXPECT_EQ(e.s, 1.f);
    EXPECT_EQ(e.flags, 0u);
    EXPECT_TRUE(h.IsLeaf(p));
  }
  const uint32_t a = h.Subdivide(2);
  EXPECT_EQ(h.first_child(2), a);
  EXPECT_EQ(h.element(2).first_child, a);
  const uint32_t b = h.Subdivide(a + 1);
  EXPECT_EQ(h.element(a + 1).first_child, b);
  EXPECT_EQ(h.polygon_of(b + 3), 2u);
  EXPECT_EQ(h.element(b).s, 0.25f);
  h.Collapse(2);
  EXPECT_TRUE(h.IsLeaf(2));
  EXPECT_EQ(h.live_element_count(), s.polygon_count());
  const uint32_t again = h.Subdivide(2);
  EXPECT_TRUE(again == a || again == b);  // a freed block
  EXPECT_TRUE(h.IsLeaf(again + 1));
  EXPECT_EQ(h.LeafAt(2, 0.9f, 0.9f), again + (s.IsQuad(2) ? 2u : 1u));
  EXPECT_EQ(h.LeafAt(0, 0.9f, 0.9f), 0u);
}

// The cached normals are the corners' own, for input polygons and their
// subdivisions alike, and cost 12 bytes a polygon in element_bytes().
TEST(HierarchyTest, CachedNormalsAreTheCornersOwn) {
  Scene s = Grid(3);
  Hierarchy plain(s), cached(s, HierarchyOptions{.cached_normals = true});
  for (Hierarchy* h : {&plain, &cached}) {
    const uint32_t first = h->Subdivide(4);
    h->Subdivide(first + 2);
  }
  ASSERT_EQ(plain.element_count(), cached.element_count());
  for (uint32_t e = 0; e < plain.element_count(); ++e) {
    std::array<glm::vec3, 4> c;
    const int n = plain.Corners(plain.polygon_of(e), c);
    const glm::vec3 expected = geometry::Normal(std::span<const glm::vec3>(c.data(), static_cast<size_t>(n)));
    ASSERT_GT(glm::length(expected), 0.99f);
    EXPECT_EQ(plain.Normal(e), expected) << "element " << e;
    EXPECT_EQ(cached.Normal(e), expected) << "element " << e;
  }
  EXPECT_EQ(cached.element_bytes() - plain.element_bytes(), s.polygon_count() * sizeof(glm::vec3));
}

TEST(HierarchyTest, PoolBytesMatchAnIndependentCount) {
  Scene s = Grid(20);
  Hierarchy h(s);
  EXPECT_EQ(h.element_bytes(), s.polygon_count() * 8u);
  EXPECT_EQ(h.polygon_element_bytes(), s.polygon_count() * 8u);
  h.Subdivide(0);
  const size_t subdivided = h.element_count() - s.polygon_count();
  EXPECT_EQ(subdivided, 4u);
  const size_t elements_lower_bound = s.polygon_count() * 8u + subdivided * (sizeof(ElementNode) + sizeof(float));
  EXPECT_GE(h.element_bytes(), elements_lower_bound);
  EXPECT_LE(h.element_bytes(), elements_lower_bound + 64 * (sizeof(ElementNode) + sizeof(float)));
  size_t children = 0;
  for (uint32_t c = 0; c < h.cluster_count(); ++c) children += h.cluster(c).child_count;
  // And each polygon's leaf cluster (CommonCluster); the samples take
  // nothing (drawn on demand).
  EXPECT_EQ(h.cluster_bytes(), h.cluster_count() * sizeof(ClusterNode) + children * sizeof(NodeId) +
                                   s.polygon_count() * sizeof(uint32_t));
}

// A cluster sample is made on demand: a point inside a polygon that lies
// below the cluster, with that polygon's normal; the one-by-one and the
// all-at-once reads agree exactly.
TEST(HierarchyTest, CompactClusterSamplesLieOnTheirPolygons) {
  Scene s = Grid(6);
  Hierarchy h(s, {.samples_per_cluster = 5});
  size_t samples = 0, children = 0;
  for (uint32_t c = 0; c < h.cluster_count(); ++c) {
    const ClusterNode& cl = h.cluster(c);
    children += cl.child_count, samples += h.sample_count(c);
    ASSERT_EQ(h.sample_count(c), 5u);
    std::multiset<uint32_t> below;
    CollectPolygons(h, NodeId::Cluster(c), below);
    std::array<ClusterSample, 8> all;
    ASSERT_EQ(h.Samples(c, all), 5u);
    std::array<ClusterSample, 2> first_two;
    ASSERT_EQ(h.Samples(c, first_two), 2u);
    for (uint32_t k = 0; k < h.sample_count(c); ++k) {
      const SamplePlace place = h.SamplePlaceOf(c, k);
      EXPECT_TRUE(below.contains(place.polygon));
      // Well inside the parameter domain (a quad's square, a triangle's corner).
      EXPECT_GE(place.a, 0.f);
      EXPECT_GE(place.b, 0.f);
      EXPECT_LE(place.a, 0.85f);
      EXPECT_LE(place.b, 0.85f);
      if (!s.IsQuad(place.polygon)) {
        EXPECT_LE(place.a + place.b, 0.9f);
      }
      const ClusterSample sample = h.Sample(c, k);
      EXPECT_EQ(sample.point, h.PointOnPolygon(place.polygon, place.a, place.b));
      EXPECT_EQ(sample.normal, h.Normal(place.polygon));
      EXPECT_EQ(sample.point, all[k].point);
      EXPECT_EQ(sample.normal, all[k].normal);
      if (k < 2) {
        EXPECT_EQ(sample.point, first_two[k].point);
      }
      // On the polygon: in its plane, and its parameters map back to the point.
      auto corners = s.Corners(place.polygon);
      EXPECT_NEAR(glm::dot(sample.normal, sample.point - corners[0]), 0.f, 1e-5f);
      const glm::vec2 uv = h.ParamAt(place.polygon, sample.point);
      EXPECT_NEAR(uv.x, place.a, 1e-4f);
      EXPECT_NEAR(uv.y, place.b, 1e-4f);
    }
  }
  // Made on demand, the samples take no bytes.
  EXPECT_EQ(samples, 5u * h.cluster_count());
  EXPECT_EQ(h.cluster_bytes(), h.cluster_count() * sizeof(ClusterNode) + children * sizeof(NodeId) + s.polygon_count() * 4u);
}

// A cluster's projected area (Hierarchy::ProjectedArea), directional, is
// exact where the model says it is: a flat cluster's A max(0, n . w), a closed box's A/4
// (Cauchy: its mean silhouette) from every direction; and for any
// cluster its mean over the sphere of directions is A/4, so that no
// cluster sends or takes more light than the isotropic model (A/4 from
// every direction, the default) in all.
TEST(HierarchyTest, ProjectedAreaIsExactForFlatAndClosedClusters) {
  Scene s;
  const uint32_t m = s.AddMaterial({"grey", glm::vec3(0.5f), glm::vec3(0.f)});
  // A floor of 4 x 4 unit quads, facing up.
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const float x = static_cast<float>(i), z = static_cast<float>(j);
      s.AddQuad(s.AddVertex({x, 0, z}), s.AddVertex({x, 0, z + 1}), s.AddVertex({x + 1, 0, z + 1}),
                s.AddVertex({x + 1, 0, z}), m);
    }
  // A closed unit cube far above it, faces outwards (6 polygons: one leaf cluster).
  const glm::vec3 o(1.5f, 20.f, 1.5f);
  std::array<uint32_t, 8> v;
  for (int k = 0; k < 8; ++k)
    v[static_cast<size_t>(k)] = s.AddVertex(o + glm::vec3(static_cast<float>(k & 1), static_cast<float>(k >> 1 & 1),
                                                          static_cast<float>(k >> 2 & 1)));
  s.AddQuad(v[0], v[1], v[3], v[2], m);  // z = 0, facing -z
  s.AddQuad(v[4], v[6], v[7], v[5], m);  // z = 1, facing +z
  s.AddQuad(v[0], v[2], v[6], v[4], m);  // x = 0, facing -x
  s.AddQuad(v[1], v[5], v[7], v[3], m);  // x = 1, facing +x
  s.AddQuad(v[0], v[4], v[5], v[1], m);  // y = 0, facing -y
  s.AddQuad(v[2], v[3], v[7], v[6], m);  // y = 1, facing +y
  Hierarchy h(s, {.directional_clusters = true});
  const Hierarchy isotropic(s);
  Rng rng(7);
  std::vector<glm::vec3> directions;
  for (int k = 0; k < 20000; ++k) {
    const float z = 2.f * rng.Uniform() - 1.f, phi = 2.f * static_cast<float>(M_PI) * rng.Uniform();
    const float r = std::sqrt(std::max(0.f, 1.f - z * z));
    directions.push_back({r * std::cos(phi), z, r * std::sin(phi)});
  }
  bool saw_flat = false, saw_box = false;
  for (uint32_t c = 0; c < h.cluster_count(); ++c) {
    std::multiset<uint32_t> below;
    CollectPolygons(h, NodeId::Cluster(c), below);
    const float area = h.cluster(c).area;
    bool flat = true, box = below.size() == 6;
    for (uint32_t p : below) flat = flat && h.Normal(p).y > 0.999f, box = box && p >= 16;
    double mean = 0.0;
    for (const glm::vec3& w : directions) {
      const float model = h.ProjectedArea(c, w);
      float exact = 0.f;
      for (uint32_t p : below) exact += h.Area(p) * std::max(0.f, glm::dot(h.Normal(p), w));
      if (flat) {
        EXPECT_NEAR(model, exact, 1e-4f * area) << "flat cluster " << c;
      }
      if (box) {
        EXPECT_NEAR(model, 0.25f * area, 1e-4f * area) << "box cluster " << c;
      }
      mean += static_cast<double>(model);
      EXPECT_EQ(isotropic.ProjectedArea(c, w), 0.25f * area);
    }
    saw_flat = saw_flat || flat, saw_box = saw_box || box;
    EXPECT_NEAR(mean / static_cast<double>(directions.size()), 0.25 * static_cast<double>(area),
                0.01 * static_cast<double>(area))
        << "cluster " << c;
  }
  EXPECT_TRUE(saw_flat);
  EXPECT_TRUE(saw_box);
  // The normals' sums are counted with the clusters, and only when kept.
  EXPECT_EQ(h.cluster_bytes(), isotropic.cluster_bytes() + h.cluster_count() * sizeof(glm::vec3));
}

}  // namespace
}  // namespace hrad

namespace hrad {
namespace {

// CommonCluster against the definition: of the clusters holding both nodes
// (found by walking the tree), the one with the fewest polygons.
TEST(HierarchyTest, CommonClusterIsTheSmallestClusterHoldingBoth) {
  const Scene scene = Grid(12);  // 288 polygons: a tree of depth about 6
  Hierarchy h(scene);
  // Each cluster's polygons, and each polygon's clusters from the root.
  std::vector<std::multiset<uint32_t>> below(h.cluster_count());
  for (uint32_t c = 0; c < h.cluster_count(); ++c) CollectPolygons(h, NodeId::Cluster(c), below[c]);
  auto holds = [&](uint32_t c, NodeId n) {
    if (!n.is_cluster()) return below[c].count(h.polygon_of(n.index())) > 0;
    for (uint32_t p : below[n.index()])
      if (below[c].count(p) == 0) return false;
    return true;
  };
  Rng rng(7, 0);
  int leaf_pairs = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    auto pick = [&] {
      const uint32_t i = rng.Below(static_cast<uint32_t>(h.cluster_count() + scene.polygon_count()));
      return i < h.cluster_count() ? NodeId::Cluster(i) : NodeId::Element(i - static_cast<uint32_t>(h.cluster_count()));
    };
    const NodeId a = pick(), b = pick();
    uint32_t expected = 0;
    for (uint32_t c = 0; c < h.cluster_count(); ++c)
      if (holds(c, a) && holds(c, b) && below[c].size() < below[expected].size()) expected = c;
    ASSERT_EQ(h.CommonCluster(a, b), expected) << "trial " << trial;
    EXPECT_EQ(h.CommonCluster(b, a), expected);
    leaf_pairs += !a.is_cluster() && !b.is_cluster() && below[expected].size() <= 8;
  }
  EXPECT_GT(leaf_pairs, 0);  // some pairs shared a leaf cluster
  // An element below a polygon's subdivision lives where its polygon does.
  const uint32_t first = h.Subdivide(5);
  EXPECT_EQ(h.CommonCluster(NodeId::Element(first + 2), NodeId::Element(5)), h.ClusterOf(NodeId::Element(5)));
}

}  // namespace
// The samples are a stratified draw by area over the cluster's polygons:
// with n samples, a polygon of area A_p in a cluster of area A gets n A_p / A
// of them, give or take one (Grid's quads are twice its triangles' area, so
// a draw by polygon count would give both the same).
TEST(HierarchyTest, ClusterSamplesAreDrawnInProportionToArea) {
  Scene s = Grid(10);
  constexpr uint32_t kSamples = 3000;
  Hierarchy h(s, {.samples_per_cluster = kSamples});
  for (uint32_t c : {0u, 1u, 2u}) {
    std::multiset<uint32_t> below;
    CollectPolygons(h, NodeId::Cluster(c), below);
    std::vector<ClusterSample> all(kSamples);
    ASSERT_EQ(h.Samples(c, all), kSamples);
    std::map<uint32_t, int> count;
    for (uint32_t k = 0; k < kSamples; ++k) {
      const SamplePlace place = h.SamplePlaceOf(c, k);
      ASSERT_TRUE(below.contains(place.polygon));
      ++count[place.polygon];
    }
    const double area = static_cast<double>(h.cluster(c).area);
    for (uint32_t p : below) {
      const double expected = kSamples * static_cast<double>(h.Area(p)) / area;
      EXPECT_NEAR(count[p], expected, 1.01) << "cluster " << c << ", polygon " << p;
    }
  }
}

}  // namespace hrad
