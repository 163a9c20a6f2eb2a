// Small scenes that stress the parts of a radiosity solver that usually break:
// singular kernels at shared edges, tiny intense sources, light leaking
// through coplanar or intersecting geometry. Each has one emitter and a camera.
#include <algorithm>
#include <cctype>
#include <utility>

#include "scene/mesh_builder.h"
#include "scene/procedural.h"

namespace hrad {

namespace {

constexpr glm::vec3 kGrey{0.6f, 0.6f, 0.6f};
constexpr glm::vec3 kBlue{0.2f, 0.3f, 0.7f};
constexpr glm::vec3 kLightReflectance{0.5f, 0.5f, 0.5f};
constexpr float kLightExitance = 100.f;   // W/m^2, for the ordinary-sized lights
constexpr float kTinyLightSide = 0.01f;   // m: 1 cm x 1 cm = 1 cm^2
constexpr float kTinyLightExitance = 1e6f;  // W/m^2: 100 W from 1 cm^2

// A downward-facing square light of side `side` centred at `centre`.
void AddCeilingLight(MeshBuilder& mb, glm::dvec3 centre, double side, uint32_t material) {
  const double h = 0.5 * side;
  mb.Quad(centre + glm::dvec3(-h, 0, -h), centre + glm::dvec3(h, 0, -h), centre + glm::dvec3(h, 0, h),
          centre + glm::dvec3(-h, 0, h), material);
}

// An upward-facing rectangle [x0, x1] x [z0, z1] at height y.
void AddFloor(MeshBuilder& mb, double x0, double x1, double z0, double z1, double y, uint32_t material) {
  mb.Quad({x0, y, z0}, {x0, y, z1}, {x1, y, z1}, {x1, y, z0}, material);
}

Camera LookAt(const char* name, glm::vec3 eye, glm::vec3 target) {
  Camera c;
  c.name = name;
  c.eye = eye;
  c.target = target;
  c.yfov = 0.9f;
  return c;
}

}  // namespace

Expected<HardCase> ParseHardCase(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (n == "shared-edge") return HardCase::kSharedEdge;
  if (n == "tiny-light") return HardCase::kTinyBrightLight;
  if (n == "coplanar-overlap") return HardCase::kCoplanarOverlap;
  if (n == "piercing") return HardCase::kPiercingPolygon;
  if (n == "bright-room") return HardCase::kBrightRoom;
  if (n == "two-sided") return HardCase::kTwoSided;
  if (n == "two-rooms") return HardCase::kTwoRooms;
  return Status::InvalidInput(
      "unknown hard case '" + name +
      "' (expected shared-edge, tiny-light, coplanar-overlap, piercing, bright-room, two-sided or two-rooms)");
}

Scene MakeHardCase(HardCase which) {
  if (which == HardCase::kBrightRoom) return MakeBrightRoom();
  if (which == HardCase::kTwoSided) return MakeTwoSided(MakeCornellBox());
  if (which == HardCase::kTwoRooms) return MakeTwoRooms();
  Scene s;
  MeshBuilder mb(s);
  const uint32_t grey = s.AddMaterial({"grey", kGrey, glm::vec3(0.f)});
  switch (which) {
    case HardCase::kSharedEdge: {
      // Floor [0,1]^2 at y = 0 and a wall at z = 0 facing +z, sharing the edge
      // y = z = 0: the point-to-area kernel is singular along it.
      const uint32_t light = s.AddMaterial({"light", kLightReflectance, glm::vec3(kLightExitance)});
      AddFloor(mb, 0, 1, 0, 1, 0, grey);
      mb.Quad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, grey);
      AddCeilingLight(mb, {0.5, 1.5, 0.5}, 0.2, light);
      s.cameras.push_back(LookAt("corner", {0.5f, 0.6f, 2.f}, {0.5f, 0.2f, 0.f}));
      break;
    }
    case HardCase::kTinyBrightLight: {
      const uint32_t light = s.AddMaterial({"tiny light", kLightReflectance, glm::vec3(kTinyLightExitance)});
      AddFloor(mb, -1, 1, -1, 1, 0, grey);
      AddCeilingLight(mb, {0.0, 1.0, 0.0}, static_cast<double>(kTinyLightSide), light);
      s.cameras.push_back(LookAt("floor", {0.f, 1.5f, 2.5f}, {0.f, 0.f, 0.f}));
      break;
    }
    case HardCase::kCoplanarOverlap: {
      // A blue square lying in the floor's plane, overlapping it in part: the
      // two fight for the same points (z-fighting, double counted light).
      const uint32_t blue = s.AddMaterial({"blue", kBlue, glm::vec3(0.f)});
      const uint32_t light = s.AddMaterial({"light", kLightReflectance, glm::vec3(kLightExitance)});
      AddFloor(mb, 0, 2, 0, 2, 0, grey);
      AddFloor(mb, 1, 2.5, 1, 2.5, 0, blue);
      AddCeilingLight(mb, {1.25, 1.5, 1.25}, 0.3, light);
      s.cameras.push_back(LookAt("above", {1.25f, 2.5f, 4.f}, {1.25f, 0.f, 1.25f}));
      break;
    }
    case HardCase::kPiercingPolygon: {
      // A wall at z = 1 (both sides, facing away from each other) and a
      // horizontal shelf at y = 0.5 passing through it: light must not leak
      // along the shelf from the lit side (z < 1) to the dark side.
      const uint32_t light = s.AddMaterial({"light", kLightReflectance, glm::vec3(kLightExitance)});
      AddFloor(mb, 0, 2, 0, 2, 0, grey);
      mb.Quad({0, 0, 1}, {0, 1.5, 1}, {2, 1.5, 1}, {2, 0, 1}, grey);  // faces -z (lit side)
      mb.Quad({0, 0, 1}, {2, 0, 1}, {2, 1.5, 1}, {0, 1.5, 1}, grey);  // faces +z (dark side)
      AddFloor(mb, 0.5, 1.5, 0.5, 1.5, 0.5, grey);                    // the piercing shelf, facing up
      AddCeilingLight(mb, {1.0, 1.4, 0.4}, 0.2, light);
      s.cameras.push_back(LookAt("dark side", {1.f, 1.2f, 3.f}, {1.f, 0.5f, 1.f}));
      break;
    }
    case HardCase::kBrightRoom:
    case HardCase::kTwoSided:
    case HardCase::kTwoRooms:
      break;  // made above
  }
  return s;
}

Scene MakeTwoSided(Scene scene) {
  Scene out = scene;
  out.polygons.clear();
  out.polygon_material.clear();
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    const PolygonIndices& i = scene.polygons[p];
    const uint32_t m = scene.polygon_material[p];
    out.polygons.push_back(i);
    out.polygon_material.push_back(m);
    if (scene.materials[m].IsEmitter()) continue;
    if (scene.VertexCount(p) == 3) {
      out.AddTriangle(i[2], i[1], i[0], m);
    } else {
      out.AddQuad(i[3], i[2], i[1], i[0], m);
    }
  }
  return out;
}

Scene MakeBrightRoom(float reflectance) {
  Scene s;
  MeshBuilder mb(s);
  const glm::vec3 rho(reflectance);
  const uint32_t surface = s.AddMaterial({"bright", rho, glm::vec3(0.f)});
  const uint32_t light = s.AddMaterial({"light", rho, glm::vec3(kLightExitance)});
  constexpr double kSide = 2.0, kLo = 0.9, kHi = 1.1;  // the light: [0.9, 1.1]^2 in the ceiling
  // Inward-facing walls and floor of [0, 2]^3 (the box's faces face outward).
  mb.Quad({0, 0, 0}, {0, 0, kSide}, {kSide, 0, kSide}, {kSide, 0, 0}, surface);              // floor, +y
  mb.Quad({0, 0, 0}, {kSide, 0, 0}, {kSide, kSide, 0}, {0, kSide, 0}, surface);              // z = 0, +z
  mb.Quad({0, 0, kSide}, {0, kSide, kSide}, {kSide, kSide, kSide}, {kSide, 0, kSide}, surface);  // z = 2, -z
  mb.Quad({0, 0, 0}, {0, kSide, 0}, {0, kSide, kSide}, {0, 0, kSide}, surface);              // x = 0, +x
  mb.Quad({kSide, 0, 0}, {kSide, 0, kSide}, {kSide, kSide, kSide}, {kSide, kSide, 0}, surface);  // x = 2, -x
  // The ceiling (facing -y) around the light, which fills its hole: the
  // room is closed, so nothing escapes and the power balance is exact:
  // sum of area x B = emitted power / (1 - rho).
  auto ceiling = [&](double x0, double x1, double z0, double z1, uint32_t material) {
    mb.Quad({x0, kSide, z0}, {x1, kSide, z0}, {x1, kSide, z1}, {x0, kSide, z1}, material);
  };
  ceiling(0, kLo, 0, kSide, surface);
  ceiling(kHi, kSide, 0, kSide, surface);
  ceiling(kLo, kHi, 0, kLo, surface);
  ceiling(kLo, kHi, kHi, kSide, surface);
  ceiling(kLo, kHi, kLo, kHi, light);
  mb.Box({0.5, 0.0, 0.6}, {1.1, 0.6, 1.2}, surface, kBoxBottom);
  s.cameras.push_back(LookAt("room", {1.8f, 1.4f, 1.9f}, {0.7f, 0.4f, 0.6f}));
  return s;
}

Scene MakeTwoRooms() {
  Scene s;
  MeshBuilder mb(s);
  const uint32_t wall = s.AddMaterial({"wall", glm::vec3(0.7f), glm::vec3(0.f)});
  const uint32_t floor = s.AddMaterial({"floor", glm::vec3(0.5f), glm::vec3(0.f)});
  const uint32_t light = s.AddMaterial({"light", kLightReflectance, glm::vec3(kLightExitance)});
  constexpr double kRoom = 3.0, kWall = 0.1, kHeight = 2.5;  // room A: x in [0, 3], room B: [3.1, 6.1]
  constexpr double kDoorZ0 = 1.05, kDoorZ1 = 1.95, kDoorTop = 2.0;
  constexpr double kB0 = kRoom + kWall, kB1 = kB0 + kRoom;
  // An axis-aligned rectangle in the plane `axis` = c, spanning [a0, a1] x
  // [b0, b1] in the next two axes (cyclically), facing +axis or -axis.
  auto rect = [&](int axis, double c, double a0, double a1, double b0, double b1, bool positive, uint32_t m) {
    auto at = [&](double a, double b) {
      glm::dvec3 p;
      p[axis] = c;
      p[(axis + 1) % 3] = a;
      p[(axis + 2) % 3] = b;
      return p;
    };
    if (positive) {
      mb.Quad(at(a0, b0), at(a1, b0), at(a1, b1), at(a0, b1), m);
    } else {
      mb.Quad(at(a0, b0), at(a0, b1), at(a1, b1), at(a1, b0), m);
    }
  };
  // axis 0 (x): a = y, b = z; axis 1 (y): a = z, b = x; axis 2 (z): a = x, b = y.
  for (const auto& [x0, x1] : {std::pair{0.0, kRoom}, std::pair{kB0, kB1}}) {
    rect(1, 0.0, 0.0, kRoom, x0, x1, true, floor);  // floor, facing up
    rect(2, 0.0, x0, x1, 0.0, kHeight, true, wall);   // z = 0, facing +z
    rect(2, kRoom, x0, x1, 0.0, kHeight, false, wall);  // z = 3, facing -z
  }
  rect(0, 0.0, 0.0, kHeight, 0.0, kRoom, true, wall);   // room A's west wall, facing +x
  rect(0, kB1, 0.0, kHeight, 0.0, kRoom, false, wall);  // room B's east wall, facing -x
  // Room A's ceiling around its light, which fills the hole (facing down).
  constexpr double kLo = 1.25, kHi = 1.75;
  rect(1, kHeight, 0.0, kRoom, 0.0, kLo, false, wall);
  rect(1, kHeight, 0.0, kRoom, kHi, kRoom, false, wall);
  rect(1, kHeight, 0.0, kLo, kLo, kHi, false, wall);
  rect(1, kHeight, kHi, kRoom, kLo, kHi, false, wall);
  rect(1, kHeight, kLo, kHi, kLo, kHi, false, light);
  rect(1, kHeight, 0.0, kRoom, kB0, kB1, false, wall);  // room B's ceiling
  // The wall between, each side in three pieces around the door.
  for (const auto& [x, positive] : {std::pair{kRoom, false}, std::pair{kB0, true}}) {
    rect(0, x, 0.0, kHeight, 0.0, kDoorZ0, positive, wall);
    rect(0, x, 0.0, kHeight, kDoorZ1, kRoom, positive, wall);
    rect(0, x, kDoorTop, kHeight, kDoorZ0, kDoorZ1, positive, wall);
  }
  // The door's passage: threshold, jambs and lintel, facing into it.
  rect(1, 0.0, kDoorZ0, kDoorZ1, kRoom, kB0, true, floor);
  rect(2, kDoorZ0, kRoom, kB0, 0.0, kDoorTop, true, wall);
  rect(2, kDoorZ1, kRoom, kB0, 0.0, kDoorTop, false, wall);
  rect(1, kDoorTop, kDoorZ0, kDoorZ1, kRoom, kB0, false, wall);
  s.cameras.push_back(LookAt("dark room", {5.8f, 1.6f, 2.8f}, {3.1f, 1.0f, 1.5f}));
  return s;
}

}  // namespace hrad
