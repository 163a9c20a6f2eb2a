// Procedural scenes: the Cornell box, halls of rooms, the furnace, and small
// hard cases for tests. Generators are deterministic: the same parameters
// (and seed) give the same polygons in the same order, on every machine.
#pragma once

#include <cstdint>
#include <string>

#include "hrad/scene.h"
#include "scene/scene_sink.h"

namespace hrad {

class Progress;

// The published Cornell box in metres with its camera (shared/notes/cornell-box.md).
Scene MakeCornellBox();

// A closed inward-facing unit cube, every face emitting `emission` W/m^2 and
// reflecting `reflectance`: the analytic answer is B = E / (1 - rho).
Scene MakeFurnace(float reflectance, float emission = 1.f);

enum class HallPreset { kSH, kMH, kCH, kXL, kXXL };

// Parses "SH", "MH", "CH", "XL", "XXL" (case-insensitive).
Expected<HallPreset> ParseHallPreset(const std::string& name);

struct HallParams {
  HallPreset preset = HallPreset::kSH;
  uint64_t seed = 1;
};

// Target input-polygon count of a preset (the paper's Table 1 for SH/MH/CH).
uint64_t HallTargetPolygons(HallPreset preset);

// Streams a hall of rooms (one chunk per room) into `sink`, and its camera.
Status GenerateHall(const HallParams& params, SceneSink& sink, Progress* progress = nullptr);

// Small hard cases for tests, each lit by one emitter.
enum class HardCase {
  kSharedEdge,        // two polygons meeting at a right angle along one edge
  kTinyBrightLight,   // a 1 cm^2 light of 10^6 W/m^2 over a floor
  kCoplanarOverlap,   // two coplanar polygons overlapping in part
  kPiercingPolygon,   // a polygon passing through a wall
};
Expected<HardCase> ParseHardCase(const std::string& name);
Scene MakeHardCase(HardCase which);

}  // namespace hrad
