// The Cornell box from the published measurements (shared/notes/cornell-box.md).
#include <array>
#include <span>

#include "geometry/polygon.h"
#include "scene/procedural.h"

namespace hrad {

namespace {

constexpr float kMillimetre = 0.001f;  // the published data is in millimetres

// Usual RGB stand-ins for the published reflectance spectra.
constexpr glm::vec3 kWhite{0.73f, 0.73f, 0.73f};
constexpr glm::vec3 kRed{0.63f, 0.065f, 0.05f};
constexpr glm::vec3 kGreen{0.14f, 0.45f, 0.091f};
constexpr glm::vec3 kLightReflectance{0.78f, 0.78f, 0.78f};
// The light's radiance as most renderers' Cornell scenes give it (Mitsuba,
// PBRT: L = (17, 12, 4) W/(m^2 sr)); hrad stores exitance E = pi L W/m^2.
constexpr float kPi = 3.14159265358979f;
constexpr glm::vec3 kLightExitance{kPi * 17.f, kPi * 12.f, kPi * 4.f};

// The camera: 35 mm lens on 25 mm film, yfov = 2 atan(12.5 / 35) = 0.686048 rad (39.31 degrees).
constexpr float kCameraYfov = 0.6860478f;

using Corners = std::array<glm::vec3, 4>;  // millimetres, counter-clockwise seen from inside the box

// Adds a published quad, as one quad if it is planar and convex, else as two
// triangles split along the shorter diagonal (ValidateScene's rule).
void AddPublishedQuad(Scene& scene, const Corners& mm, uint32_t material) {
  Corners m;
  for (int i = 0; i < 4; ++i) m[i] = mm[i] * kMillimetre;
  uint32_t v[4];
  for (int i = 0; i < 4; ++i) v[i] = scene.AddVertex(m[i]);
  if (geometry::IsPlanarConvexQuad(std::span<const glm::vec3, 4>(m))) {
    scene.AddQuad(v[0], v[1], v[2], v[3], material);
  } else if (glm::length(m[2] - m[0]) <= glm::length(m[3] - m[1])) {
    scene.AddTriangle(v[0], v[1], v[2], material);
    scene.AddTriangle(v[0], v[2], v[3], material);
  } else {
    scene.AddTriangle(v[0], v[1], v[3], material);
    scene.AddTriangle(v[1], v[2], v[3], material);
  }
}

}  // namespace

Scene MakeCornellBox() {
  Scene s;
  const uint32_t white = s.AddMaterial({"white", kWhite, glm::vec3(0.f)});
  const uint32_t red = s.AddMaterial({"red", kRed, glm::vec3(0.f)});
  const uint32_t green = s.AddMaterial({"green", kGreen, glm::vec3(0.f)});
  const uint32_t light = s.AddMaterial({"light", kLightReflectance, kLightExitance});

  // Room (cornell-box.md; red is on the camera's left at x = 556, green on its right at x = 0).
  AddPublishedQuad(s, {{{552.8f, 0, 0}, {0, 0, 0}, {0, 0, 559.2f}, {549.6f, 0, 559.2f}}}, white);  // floor
  AddPublishedQuad(s, {{{556, 548.8f, 0}, {556, 548.8f, 559.2f}, {0, 548.8f, 559.2f}, {0, 548.8f, 0}}},
                   white);  // ceiling
  AddPublishedQuad(s, {{{549.6f, 0, 559.2f}, {0, 0, 559.2f}, {0, 548.8f, 559.2f}, {556, 548.8f, 559.2f}}},
                   white);  // back wall
  AddPublishedQuad(s, {{{0, 0, 559.2f}, {0, 0, 0}, {0, 548.8f, 0}, {0, 548.8f, 559.2f}}}, green);
  AddPublishedQuad(s, {{{552.8f, 0, 0}, {549.6f, 0, 559.2f}, {556, 548.8f, 559.2f}, {556, 548.8f, 0}}}, red);
  // The light, 0.1 mm below the ceiling, facing down.
  AddPublishedQuad(s, {{{343, 548.7f, 227}, {343, 548.7f, 332}, {213, 548.7f, 332}, {213, 548.7f, 227}}}, light);

  // Short box: top and four sides (its bottom rests on the floor).
  AddPublishedQuad(s, {{{130, 165, 65}, {82, 165, 225}, {240, 165, 272}, {290, 165, 114}}}, white);
  AddPublishedQuad(s, {{{290, 0, 114}, {290, 165, 114}, {240, 165, 272}, {240, 0, 272}}}, white);
  AddPublishedQuad(s, {{{130, 0, 65}, {130, 165, 65}, {290, 165, 114}, {290, 0, 114}}}, white);
  AddPublishedQuad(s, {{{82, 0, 225}, {82, 165, 225}, {130, 165, 65}, {130, 0, 65}}}, white);
  AddPublishedQuad(s, {{{240, 0, 272}, {240, 165, 272}, {82, 165, 225}, {82, 0, 225}}}, white);
  // Tall box.
  AddPublishedQuad(s, {{{423, 330, 247}, {265, 330, 296}, {314, 330, 456}, {472, 330, 406}}}, white);
  AddPublishedQuad(s, {{{423, 0, 247}, {423, 330, 247}, {472, 330, 406}, {472, 0, 406}}}, white);
  AddPublishedQuad(s, {{{472, 0, 406}, {472, 330, 406}, {314, 330, 456}, {314, 0, 456}}}, white);
  AddPublishedQuad(s, {{{314, 0, 456}, {314, 330, 456}, {265, 330, 296}, {265, 0, 296}}}, white);
  AddPublishedQuad(s, {{{265, 0, 296}, {265, 330, 296}, {423, 330, 247}, {423, 0, 247}}}, white);

  Camera cam;
  cam.name = "cornell";
  cam.eye = glm::vec3(278, 273, -800) * kMillimetre;
  cam.target = glm::vec3(278, 273, 0) * kMillimetre;  // along +z
  cam.up = {0.f, 1.f, 0.f};
  cam.yfov = kCameraYfov;
  cam.aspect = 1.f;
  s.cameras.push_back(cam);
  return s;
}

}  // namespace hrad
