// The input scene: diffuse polygons, their materials, emitters and cameras.
//
// Polygons are stored as a structure of arrays. Each polygon is four vertex
// indices: a planar convex quad (v0 v1 v2 v3, counter-clockwise seen from its
// front) or a triangle, written as a quad whose last index repeats the third
// (v3 == v2), which is also how Embree encodes triangles in a quad mesh.
//
// Units and conventions (the same as Blender reading the same glTF file):
//  - lengths in metres;
//  - Material::reflectance is the diffuse albedo rho per linear RGB channel, in [0, 1);
//  - Material::emission is the emitted exitance E in W/m^2 per channel. glTF
//    stores emitted *radiance*: emissiveFactor x KHR_materials_emissive_strength
//    is read as L, and E = pi * L (a Lambertian emitter), and written back as
//    L = E / pi;
//  - a polygon emits and reflects from its front side only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "hrad/status.h"

namespace hrad {

struct Material {
  std::string name;
  glm::vec3 reflectance{0.5f};  // diffuse albedo, each channel in [0, 1)
  glm::vec3 emission{0.0f};     // exitance E, W/m^2, each channel >= 0
  bool IsEmitter() const { return emission.x > 0.f || emission.y > 0.f || emission.z > 0.f; }
};

// A pinhole camera. yfov is the full vertical field of view in radians;
// aspect = width / height of the image it was made for.
struct Camera {
  std::string name;
  glm::vec3 eye{0.f};
  glm::vec3 target{0.f, 0.f, -1.f};
  glm::vec3 up{0.f, 1.f, 0.f};
  float yfov = 0.6858f;
  float aspect = 1.f;
};

using PolygonIndices = std::array<uint32_t, 4>;

struct Scene {
  std::vector<glm::vec3> positions;
  std::vector<PolygonIndices> polygons;
  std::vector<uint32_t> polygon_material;  // index into materials, one per polygon
  std::vector<Material> materials;
  std::vector<Camera> cameras;

  size_t polygon_count() const { return polygons.size(); }
  bool IsQuad(size_t p) const { return polygons[p][3] != polygons[p][2]; }
  int VertexCount(size_t p) const { return IsQuad(p) ? 4 : 3; }
  const Material& MaterialOf(size_t p) const { return materials[polygon_material[p]]; }
  // The four corner positions of polygon p (a triangle repeats its third);
  // the first VertexCount(p) of them are the polygon.
  std::array<glm::vec3, 4> Corners(size_t p) const {
    const PolygonIndices& i = polygons[p];
    return {positions[i[0]], positions[i[1]], positions[i[2]], positions[i[3]]};
  }

  uint32_t AddVertex(glm::vec3 p) {
    positions.push_back(p);
    return static_cast<uint32_t>(positions.size() - 1);
  }
  uint32_t AddMaterial(Material m) {
    materials.push_back(std::move(m));
    return static_cast<uint32_t>(materials.size() - 1);
  }
  void AddTriangle(uint32_t a, uint32_t b, uint32_t c, uint32_t material) {
    polygons.push_back({a, b, c, c});
    polygon_material.push_back(material);
  }
  void AddQuad(uint32_t a, uint32_t b, uint32_t c, uint32_t d, uint32_t material) {
    polygons.push_back({a, b, c, d});
    polygon_material.push_back(material);
  }
  // Bytes held by the geometry arrays (positions, polygons, materials per
  // polygon), counted from their capacities: the memory the loaded input
  // geometry occupies, excluding material and camera records.
  size_t GeometryBytes() const;
};

// What validation found and changed.
struct ValidationReport {
  size_t dropped_zero_area = 0;       // polygons of (near) zero area removed
  size_t split_nonplanar_quads = 0;   // quads not planar or not convex, split into two triangles
  size_t cut_coplanar_overlaps = 0;   // polygons cut around a smaller one overlapping them in their plane
  size_t cut_covered = 0;             // polygons cut around one just in front of them (their covered part left out)
  size_t cut_pierced_polygons = 0;    // polygons cut along a wall they pass through
  std::vector<std::string> warnings;  // human-readable, one per kind of fix
};

// Checks a scene and repairs what can be repaired without guessing:
//  - errors (returned, scene unchanged): a non-finite coordinate, a vertex
//    index or material index out of range, reflectance outside [0, 1),
//    negative or non-finite emission, a non-finite camera;
//  - repairs (counted in the report): zero-area polygons are dropped, quads
//    that are not planar and convex are split into two triangles, unused
//    vertices are kept, and of two polygons that overlap in one plane
//    within the visibility's offset (1e-5 of the bounding diagonal), facing
//    the same way, the larger is cut around the smaller
//    (scene/coplanar_overlaps.h: both would reflect the light they share),
//    and one just behind another that faces the same way, within 1e-2 of
//    the covered part's size, is cut around it (the covered part is a dark
//    cavity no one sees: the cover's outline meshed across it would darken
//    the rim),
//    and a polygon that passes through a wall is cut along the wall's plane
//    (scene/pierced_polygons.h: it would carry light through the wall).
// `source` names the file (or generator) in error messages. With
// CuttingRepairs::kOff the two repairs that cut polygons into pieces on new
// vertices (the overlaps and the pierced polygons) are left out: for a lit
// scene, whose vertices carry the radiosity a solve wrote.
enum class CuttingRepairs { kOn, kOff };
Status ValidateScene(Scene& scene, const std::string& source, ValidationReport* report = nullptr,
                     CuttingRepairs cutting = CuttingRepairs::kOn);

}  // namespace hrad
