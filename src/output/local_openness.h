// How open a point is to the light of far surfaces: of the light that
// reaches it from surfaces beyond a reach, the share that no surface
// nearer than the reach blocks. Rays stratified over the cosine
// distribution, seeded by the point so that every run and every thread
// draws the same, each followed through the surfaces it meets.
//
// What it is for (output/lit_scene_writer.cpp): the solve's leaves receive
// the light of far surfaces as their links' mean, with the visibility that
// their receivers' samples saw; an occluder nearer than a receiver's size
// (the board of a shelf 5 cm above the floor, a table's top over the floor
// under it) shadows parts of it that no link resolved. Per point against a
// reference, those shadows were most of the error: in the MH hall 58% of
// the squared relative error was at 1,169 points at least twice too
// bright, 26% at 52 floor points under shelves.
//
// Each ray is weighted by what it would bring from afar: the light of the
// first surface facing it at a distance of the reach or more (passing
// through backs). A direction that sees no lit far surface weighs nothing,
// so a wall beside the point, behind which nothing is lit, is no shadow:
// counting the closed share of the hemisphere alone (each ray weighing the
// same) darkened every corner of the Cornell box's walls and ceiling, its
// indirect light 2-5% low at epsilon 3e-6, where without the shadows it was
// within 1%. The back of a surface nearer than `touching` (a cover 0.1 mm
// over the point's surface, the point on the edge of its shadow, as the
// Cornell box's ceiling is at its light) neither blocks nor weighs: a point
// a millimetre away sees past it. (Fronts that near still block: the wall
// of a slot 1 cm wide.)
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/vec3.hpp>

#include "visibility/visibility.h"

namespace hrad {

inline constexpr int kOpennessRays = 16;  // a 4 x 4 stratification of the cosine hemisphere
// Surfaces a ray is followed through, at most.
inline constexpr int kOpennessSteps = 6;

// What the surface a ray met sends back along it (`direction`, unit): a
// non-negative number (the lit scene's writer: 1 for a surface that
// reflects, 0 for one that does not), or a negative one where the ray met
// the surface's back.
using FarLight = std::function<float(const Hit& hit, glm::vec3 point, glm::vec3 direction)>;

// The surfaces that kOpennessRays rays from one point meet, out to the
// first surface facing each beyond the largest reach asked.
class FarView {
 public:
  // Casts from `x` (on polygon `self`, which the rays pass, of unit normal
  // `n`); adds the rays cast to `*rays`. A ray that nothing meets within
  // the largest reach (a short segment tells) is taken to bring 1, as the
  // wall of a room would, and is not followed. Thread-safe (the serial
  // intersection, if `light` is). With no reach (<= 0) it casts none.
  void Cast(const Visibility& visibility, uint32_t self, glm::vec3 x, glm::vec3 n, float touching,
            float largest_reach, const FarLight& light, uint64_t* rays);
  // The share in [0, 1] of the far light beyond `reach` (<= the largest
  // reach cast) that nothing nearer blocks; 1 where no ray sees any, or
  // where nothing was cast.
  float Openness(float reach) const;

 private:
  struct Met {
    float t;      // distance from the point
    float light;  // FarLight's
  };
  std::vector<Met> met_;                      // ray by ray, each by distance
  std::array<uint8_t, kOpennessRays> count_{};  // of met_, per ray
};

}  // namespace hrad
