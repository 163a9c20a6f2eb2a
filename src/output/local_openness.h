// How open a point is to light from afar: the cosine-weighted share of its
// hemisphere that no surface closes within `reach` (short rays, stratified
// over the cosine distribution, seeded by the point so that every run and
// every thread draws the same ones).
//
// What it is for (output/lit_scene_writer.cpp): the solve's leaves receive
// the light of far surfaces as their links' mean, with the visibility that
// their receivers' samples saw; an occluder nearer than a leaf's size (the
// board of a shelf 5 cm above the floor, a table's top over the floor
// under it) shadows parts of the leaf that no link resolved. Per point
// against a reference, those shadows were most of the error: in the MH
// hall 58% of the squared relative error was at 1,169 points at least
// twice too bright, 26% at 52 floor points under shelves.
#pragma once

#include <cstdint>

#include <glm/vec3.hpp>

#include "visibility/visibility.h"

namespace hrad {

inline constexpr int kOpennessRays = 16;  // a 4 x 4 stratification of the cosine hemisphere

// The share in [0, 1] of kOpennessRays cosine-distributed rays from `x`
// (on a surface of unit normal `n`) that nothing blocks within `reach`.
// Thread-safe (the serial visibility test).
float LocalOpenness(const Visibility& visibility, glm::vec3 x, glm::vec3 n, float reach);

}  // namespace hrad
