// NearField: the light of near surfaces gathered again at points, on a
// floor meeting a wall along a shared edge (a crease), with one link
// between the two polygons held at the floor's whole (its four children
// inherit it).
#include <array>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "hierarchy/hierarchy.h"
#include "solver/near_field.h"
#include "transport/form_factor.h"
#include "transport/transfer.h"
#include "util/parallel.h"

namespace hrad {
namespace {

// Floor y = 0, x and z in [0, 1], facing +y (polygon 0); wall z = `wall_z`,
// x and y in [0, 1], facing +z (polygon 1), emitting `emission`.
Scene Crease(float wall_z, glm::vec3 emission) {
  Scene s;
  const uint32_t floor = s.AddMaterial(Material{"floor", glm::vec3(0.5f), glm::vec3(0.f)});
  const uint32_t wall = s.AddMaterial(Material{"wall", glm::vec3(0.5f), emission});
  s.AddQuad(s.AddVertex({0, 0, 0}), s.AddVertex({0, 0, 1}), s.AddVertex({1, 0, 1}), s.AddVertex({1, 0, 0}), floor);
  s.AddQuad(s.AddVertex({0, 0, wall_z}), s.AddVertex({1, 0, wall_z}), s.AddVertex({1, 1, wall_z}),
            s.AddVertex({0, 1, wall_z}), wall);
  return s;
}

struct Fixture {
  // `wall_split`: the wall's four children get radiosity 2 wall_b in its
  // lower half and 0 above (their mean still wall_b).
  explicit Fixture(float wall_z = 0.f, glm::vec3 emission = glm::vec3(0.f), glm::vec3 floor_b = glm::vec3(0.5f),
                   glm::vec3 wall_b = glm::vec3(2.f), bool leaf_corrected = false, bool wall_split = false)
      : scene(Crease(wall_z, emission)), hierarchy(scene), transfer(hierarchy, nullptr, TransferOptions{}) {
    first_child = hierarchy.Subdivide(0);
    if (wall_split) wall_child = hierarchy.Subdivide(1);
    const float k = transfer.Unoccluded(NodeId::Element(0), NodeId::Element(1));
    links.push_back(Link::Make(NodeId::Element(0), NodeId::Element(1), k, 1.f, 0.f, 0, 0));
    state.element_radiosity.assign(hierarchy.element_count(), floor_b);
    state.element_radiosity[1] = wall_b;
    if (wall_split)
      for (uint32_t c = wall_child; c < wall_child + 4; ++c)
        state.element_radiosity[c] = Centre(c).y < 0.5f ? 2.f * wall_b : glm::vec3(0.f);
    state.cluster_radiosity.assign(hierarchy.cluster_count(), glm::vec3(0.f));
    field =
        std::make_unique<NearField>(hierarchy, links, state, glm::vec3(1.f), leaf_corrected, ThreadPool::Default());
    field->Prepare(0, floor);
  }

  std::array<glm::vec3, 4> Corners(uint32_t element) const {
    std::array<glm::vec3, 4> c;
    hierarchy.Corners(element, c);
    return c;
  }
  glm::vec3 Centre(uint32_t element) const { return hierarchy.Center(NodeId::Element(element)); }
  // The area form factor of an element of the floor to the wall.
  double AreaFactor(uint32_t element) const {
    const std::array<glm::vec3, 4> r = Corners(element), e = Corners(1);
    return transport::FormFactor(r, e).value;
  }
  double PointFactor(glm::vec3 x, uint32_t emitter = 1) const {
    const std::array<glm::vec3, 4> e = Corners(emitter);
    return transport::PointToPolygonFormFactor(glm::dvec3(x), glm::dvec3(0, 1, 0), e);
  }

  Scene scene;
  Hierarchy hierarchy;
  TransferEvaluator transfer;
  uint32_t first_child = 0;
  uint32_t wall_child = 0;
  std::vector<Link> links;
  RadiosityState state;
  std::unique_ptr<NearField> field;
  NearField::Polygon floor;
};

TEST(NearFieldTest, AtIsThePointFormFactorTimesWhatTheWallReflects) {
  Fixture f;  // the wall reflects 2 W/m^2, emits nothing
  EXPECT_EQ(f.field->near_links(), 2u);  // both ends: the floor's, and the wall's (its own leaf's link)
  for (float z : {0.05f, 0.2f, 0.45f, 0.6f, 0.9f}) {
    for (float x : {0.1f, 0.5f, 0.8f}) {
      const glm::vec3 p(x, 0.f, z);
      const double exact = 2.0 * f.PointFactor(p);
      const glm::vec3 at = f.field->At(f.floor, p);
      // Exact in the children next to the wall (each point its kernel);
      // a bilinear fit where the wall is a child's diameter away
      // (NearField::kSmoothDiameters): measured 5.1% at most.
      EXPECT_NEAR(at.x, exact, (z < 0.5f ? 1e-4 : 0.08) * exact) << x << " " << z;
      EXPECT_FLOAT_EQ(at.x, at.y);
    }
  }
  // The light falls off away from the wall: the variation the leaves' means hide.
  EXPECT_GT(f.field->At(f.floor, {0.5f, 0.f, 0.05f}).x, 2.f * f.field->At(f.floor, {0.5f, 0.f, 0.6f}).x);
}

TEST(NearFieldTest, AtOnTheContactLineIsTheLimitFromTheReceiversSide) {
  Fixture f;
  const glm::vec3 on_line(0.5f, 0.f, 0.f);
  // The point kernel itself is 0 there (the point lies in the wall's plane).
  EXPECT_EQ(f.PointFactor(on_line), 0.0);
  const double limit = 2.0 * f.PointFactor({0.5f, 0.f, 1e-5f});
  EXPECT_GT(limit, 0.5);  // most of a half-space: the wall fills the floor point's horizon
  EXPECT_NEAR(f.field->At(f.floor, on_line).x, limit, 1e-3 * limit);
}

TEST(NearFieldTest, LeafShiftGivesEachChildItsOwnMeanOfTheInheritedLink) {
  Fixture f;
  double weighted = 0.0, magnitude = 0.0;
  for (uint32_t k = 0; k < 4; ++k) {
    const uint32_t child = f.first_child + k;
    const double own = f.AreaFactor(child), given = f.AreaFactor(0);
    const double expected = 2.0 * (own - given);
    const double shift = static_cast<double>(f.field->LeafShift(f.floor, f.Centre(child)).x);
    // The Gauss points' mean of the kernel, against the area form factor
    // (the children along the crease hold its singular edge).
    EXPECT_NEAR(shift, expected, 0.1 * std::abs(expected) + 0.01 * 2.0 * given) << "child " << k;
    EXPECT_EQ(shift > 0.0, own > given) << "child " << k;  // brighter by the wall, darker away
    weighted += static_cast<double>(f.hierarchy.Area(child)) * shift;
    magnitude += static_cast<double>(f.hierarchy.Area(child)) * std::abs(shift);
  }
  // The floor keeps (about) its mean: what the children by the wall gain, the others lose.
  EXPECT_LT(std::abs(weighted), 0.1 * magnitude);
}

TEST(NearFieldTest, ALeafCorrectedSolveKeepsItsLeavesMeansButNotTheirVariation) {
  Fixture plain;
  Fixture corrected(0.f, glm::vec3(0.f), glm::vec3(0.5f), glm::vec3(2.f), true);
  for (uint32_t k = 0; k < 4; ++k) {
    const glm::vec3 c = plain.Centre(plain.first_child + k);
    EXPECT_NE(plain.field->LeafShift(plain.floor, c).x, 0.f) << k;
    EXPECT_EQ(corrected.field->LeafShift(corrected.floor, c).x, 0.f) << k;  // the solve's own kernels
    EXPECT_FLOAT_EQ(corrected.field->At(corrected.floor, c).x, plain.field->At(plain.floor, c).x) << k;
  }
}

TEST(NearFieldTest, EmissionIsLeftToTheDirectLightInAtButNotInTheShift) {
  Fixture plain;                                        // B 2, E 0
  Fixture emitting(0.f, glm::vec3(1.5f));               // B 2, E 1.5: reflects 0.5
  const glm::vec3 p(0.5f, 0.f, 0.2f);
  EXPECT_NEAR(emitting.field->At(emitting.floor, p).x, 0.25f * plain.field->At(plain.floor, p).x, 1e-6);
  const glm::vec3 c = plain.Centre(plain.first_child);
  EXPECT_NEAR(emitting.field->LeafShift(emitting.floor, c).x, plain.field->LeafShift(plain.floor, c).x, 1e-6);
}

TEST(NearFieldTest, AtTakesWhatEachPartOfASubdividedEmitterReflects) {
  // The link holds the wall whole, but the wall has leaves of its own: its
  // lower half reflects 4 W/m^2, its upper half nothing (their mean the
  // wall's 2). Near the crease each part sends its own.
  Fixture f(0.f, glm::vec3(0.f), glm::vec3(0.5f), glm::vec3(2.f), false, true);
  for (float z : {0.05f, 0.2f, 0.45f}) {
    const glm::vec3 p(0.5f, 0.f, z);
    double exact = 0.0;
    for (uint32_t c = f.wall_child; c < f.wall_child + 4; ++c)
      exact += static_cast<double>(f.state.element_radiosity[c].x) * f.PointFactor(p, c);
    const double mean = 2.0 * f.PointFactor(p);
    EXPECT_NEAR(f.field->At(f.floor, p).x, exact, 1e-4 * exact) << z;
    EXPECT_GT(exact, 1.2 * mean) << z;  // the wall's mean would have missed it
  }
}

TEST(NearFieldTest, FarGatheredCountsTheFarLinksReflectedLightAtTheirReceivers) {
  // The wall 20 m away: its link, held at the floor's root, is far.
  Fixture far(-20.f, glm::vec3(1.5f));  // the wall reflects 2 - 1.5
  const float k = far.links[0].unoccluded;
  EXPECT_NEAR(far.field->FarGathered(0), 3.f * 0.5f * k, 1e-6f * k);  // three channels
  for (uint32_t c = far.first_child; c < far.first_child + 4; ++c) EXPECT_EQ(far.field->FarGathered(c), 0.f);
  EXPECT_EQ(far.field->FarFromClusters(0), 0.f);  // no cluster link
  // At the crease the link is near: its light is the near field's.
  Fixture near;
  EXPECT_EQ(near.field->FarGathered(0), 0.f);
  EXPECT_EQ(near.field->FarGathered(1), 0.f);
}

TEST(NearFieldTest, FarOrFaintLinksStayInTheMeans) {
  // The wall 20 m away: the link is not near the floor.
  Fixture far(-20.f);
  EXPECT_EQ(far.field->near_links(), 0u);
  EXPECT_EQ(far.field->At(far.floor, {0.5f, 0.f, 0.1f}).x, 0.f);
  EXPECT_EQ(far.field->LeafShift(far.floor, far.Centre(far.first_child)).x, 0.f);
  // A floor a million times brighter than what the wall brings it: only
  // the wall's end is near.
  Fixture faint(0.f, glm::vec3(0.f), glm::vec3(1e6f));
  EXPECT_EQ(faint.field->near_links(), 1u);
  EXPECT_EQ(faint.field->At(faint.floor, {0.5f, 0.f, 0.1f}).x, 0.f);
}

}  // namespace
}  // namespace hrad
