#include "scene/polygon_cutting.h"

#include <cmath>

#include "geometry/polygon.h"

namespace hrad::cutting {

Plane PlaneOf(const Scene& s, size_t p) {
  const std::array<glm::vec3, 4> c = s.Corners(p);
  const size_t k = static_cast<size_t>(s.VertexCount(p));
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < k; ++i) sum += glm::cross(glm::dvec3(c[i]), glm::dvec3(c[(i + 1) % k]));
  const double len = glm::length(sum);
  const glm::dvec3 n = len > 0.0 ? sum / len : glm::dvec3(0.0);
  return {n, glm::dot(n, glm::dvec3(c[0])), 0.5 * len};
}

size_t ReplaceByPieces(Scene& scene, const std::vector<CutPolygon>& cuts, double min_area_share) {
  if (cuts.empty()) return 0;
  const size_t count = scene.polygon_count();
  // Each cut polygon's pieces take its place in the order (a caller's
  // spatial or file order keeps its neighbours together).
  std::vector<const CutPolygon*> cut_of(count, nullptr);
  for (const CutPolygon& cut : cuts) cut_of[cut.polygon] = &cut;
  std::vector<PolygonIndices> polygons;
  std::vector<uint32_t> materials;
  polygons.reserve(count + cuts.size());
  materials.reserve(count + cuts.size());
  size_t pieces = 0;
  for (size_t p = 0; p < count; ++p) {
    const uint32_t material = scene.polygon_material[p];
    if (!cut_of[p]) {
      polygons.push_back(scene.polygons[p]);
      materials.push_back(material);
      continue;
    }
    const double min_area = min_area_share * PlaneOf(scene, static_cast<uint32_t>(p)).area;
    auto add = [&](const PolygonIndices& polygon) {
      polygons.push_back(polygon);
      materials.push_back(material);
      ++pieces;
    };
    for (const Loop& piece : cut_of[p]->pieces) {
      const uint32_t first = static_cast<uint32_t>(scene.positions.size());
      for (const glm::dvec3& x : piece) scene.positions.push_back(glm::vec3(x));
      // A fan of quads (0, i, i+1, i+2) and at most one triangle: each a
      // convex part of the convex piece, half the polygons of a fan of
      // triangles. A quad that rounding made non-planar is two triangles.
      auto triangle = [&](uint32_t a, uint32_t b, uint32_t c) {
        std::array<glm::vec3, 3> t{glm::vec3(piece[a]), glm::vec3(piece[b]), glm::vec3(piece[c])};
        if (geometry::Area(t) > min_area) add({first + a, first + b, first + c, first + c});
      };
      for (uint32_t i = 1; i + 1 < piece.size();) {
        if (i + 2 < piece.size()) {
          std::array<glm::vec3, 4> q{glm::vec3(piece[0]), glm::vec3(piece[i]), glm::vec3(piece[i + 1]),
                                     glm::vec3(piece[i + 2])};
          if (geometry::IsPlanarConvexQuad(q)) {
            add({first, first + i, first + i + 1, first + i + 2});
          } else {
            triangle(0, i, i + 1);
            triangle(0, i + 1, i + 2);
          }
          i += 2;
        } else {
          triangle(0, i, i + 1);
          i += 1;
        }
      }
    }
  }
  scene.polygons = std::move(polygons);
  scene.polygon_material = std::move(materials);
  return pieces;
}

}  // namespace hrad::cutting
