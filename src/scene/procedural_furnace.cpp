// The furnace: a closed unit cube seen from inside, every face emitting and
// reflecting the same. Its radiosity is B = E / (1 - rho) everywhere, the
// simplest analytic check of a solver (and of energy conservation).
#include <map>
#include <tuple>

#include "scene/procedural.h"

namespace hrad {

Scene MakeFurnace(float reflectance, float emission, uint32_t subdivisions) {
  const uint32_t n = subdivisions < 1 ? 1u : subdivisions;
  Scene s;
  const uint32_t mat = s.AddMaterial({"furnace", glm::vec3(reflectance), glm::vec3(emission)});

  // Vertices on the cube's surface lattice, shared between faces so that the
  // enclosure is closed by index (every edge used by exactly two polygons).
  std::map<std::tuple<uint32_t, uint32_t, uint32_t>, uint32_t> index;
  auto vertex = [&](uint32_t i, uint32_t j, uint32_t k) {
    auto [it, fresh] = index.try_emplace({i, j, k}, 0u);
    if (fresh) {
      const float inv = 1.f / static_cast<float>(n);
      it->second = s.AddVertex({static_cast<float>(i) * inv, static_cast<float>(j) * inv,
                                static_cast<float>(k) * inv});
    }
    return it->second;
  };

  // Each face: the fixed axis and its value, and two in-plane axes (u, v)
  // ordered so that u x v points into the cube.
  struct Face {
    int axis;   // 0 x, 1 y, 2 z
    bool high;  // face at coordinate 1 (else 0)
    int u, v;
  };
  constexpr Face kFaces[6] = {
      {0, false, 1, 2}, {0, true, 2, 1},  // x = 0 faces +x: y x z = +x; x = 1: z x y = -x
      {1, false, 2, 0}, {1, true, 0, 2},  // y = 0: z x x = +y; y = 1: x x z = -y
      {2, false, 0, 1}, {2, true, 1, 0},  // z = 0: x x y = +z; z = 1: y x x = -z
  };
  for (const Face& f : kFaces) {
    for (uint32_t a = 0; a < n; ++a)
      for (uint32_t b = 0; b < n; ++b) {
        auto corner = [&](uint32_t du, uint32_t dv) {
          uint32_t c[3];
          c[f.axis] = f.high ? n : 0u;
          c[f.u] = a + du;
          c[f.v] = b + dv;
          return vertex(c[0], c[1], c[2]);
        };
        s.AddQuad(corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1), mat);
      }
  }

  Camera cam;
  cam.name = "inside";
  cam.eye = {0.5f, 0.5f, 0.5f};
  cam.target = {0.5f, 0.5f, 0.f};
  cam.yfov = 1.2f;  // about 69 degrees: sees the far face and parts of four others
  s.cameras.push_back(cam);
  return s;
}

}  // namespace hrad
