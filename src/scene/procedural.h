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
// reflecting `reflectance`: the analytic answer is B = E / (1 - rho). Each
// face is an n x n grid of quads (n = `subdivisions`), vertices shared, so the
// enclosure is closed by index.
Scene MakeFurnace(float reflectance, float emission = 1.f, uint32_t subdivisions = 1);

enum class HallPreset { kSH, kMH, kCH, kXL, kXXL };

// Parses "SH", "MH", "CH", "XL", "XXL" (case-insensitive).
Expected<HallPreset> ParseHallPreset(const std::string& name);

struct HallParams {
  HallPreset preset = HallPreset::kSH;
  uint64_t seed = 1;
  // 0: the preset's grid of rooms. Otherwise a hall of rooms_x x rooms_z
  // rooms furnished as the preset's (for quick tests).
  uint32_t rooms_x = 0, rooms_z = 0;
};

// Every hall's rooms (metres): room (ix, iz) has its interior at
// x in [ix * kHallRoomPitch, ix * kHallRoomPitch + kHallRoomSize],
// y in [0, kHallRoomHeight], z likewise with iz; walls are kHallWallThickness
// thick. Its chunk, named "room_<ix>_<iz>", also holds the reveals of the
// doors in its +x and +z walls, so it lies within the cell
// [ix * pitch, (ix + 1) * pitch] x [0, height] x [iz * pitch, (iz + 1) * pitch].
inline constexpr float kHallRoomSize = 6.f;
inline constexpr float kHallRoomHeight = 3.f;
inline constexpr float kHallWallThickness = 0.2f;
inline constexpr float kHallRoomPitch = kHallRoomSize + kHallWallThickness;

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
  kBrightRoom,        // MakeBrightRoom() at kBrightRoomReflectance
  kTwoSided,          // MakeTwoSided(MakeCornellBox())
  kTwoRooms,          // MakeTwoRooms(): the second room lit only through a door
};
Expected<HardCase> ParseHardCase(const std::string& name);
Scene MakeHardCase(HardCase which);

// Two 3 x 3 x 2.5 m rooms side by side along x, joined by a 0.9 x 2 m door
// in the 0.1 m wall between them (its jambs, lintel and threshold are
// polygons too, so both rooms are closed but for the door): the first room
// has a 0.5 m square light of 100 W/m^2 set in its ceiling, the second
// none, so all of its light comes through the door (issue 16's scene of a
// peer's table). Walls and ceilings reflect 0.7, floors 0.5; a camera in
// the second room looks back at the door. 24 polygons.
Scene MakeTwoRooms();

// A closed bright room: a 2 m cube seen from inside, every surface (walls,
// floor, ceiling, a 0.6 m box on the floor and the light itself)
// reflecting `reflectance`, lit by one 0.2 m square light of 100 W/m^2
// set in the ceiling (4 W). Nothing escapes, so the light bounces
// ~1 / (1 - rho) times and the sum of area x B over every surface is
// exactly 4 W / (1 - rho): the case where a solver stops before it has
// converged or gains energy.
inline constexpr float kBrightRoomReflectance = 0.95f;
Scene MakeBrightRoom(float reflectance = kBrightRoomReflectance);

// `scene` with every surface two-sided as MGF's default reads it: each
// polygon that emits nothing followed by its back-to-back twin (the same
// vertices, turned round). Of the Cornell box the twins face the outside
// and the insides of the blocks, which no light reaches: its radiosity is
// the one-sided box's, at twice the polygons, coincident in pairs.
Scene MakeTwoSided(Scene scene);

}  // namespace hrad
