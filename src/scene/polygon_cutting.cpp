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
  std::vector<bool> removed(count, false);
  std::vector<PolygonIndices> extra;
  std::vector<uint32_t> extra_material;
  for (const CutPolygon& cut : cuts) {
    removed[cut.polygon] = true;
    const double min_area = min_area_share * PlaneOf(scene, cut.polygon).area;
    const uint32_t material = scene.polygon_material[cut.polygon];
    for (const Loop& piece : cut.pieces) {
      const uint32_t first = static_cast<uint32_t>(scene.positions.size());
      for (const glm::dvec3& x : piece) scene.positions.push_back(glm::vec3(x));
      // A fan of quads (0, i, i+1, i+2) and at most one triangle: each a
      // convex part of the convex piece, half the polygons of a fan of
      // triangles. A quad that rounding made non-planar is two triangles.
      auto triangle = [&](uint32_t a, uint32_t b, uint32_t c) {
        std::array<glm::vec3, 3> t{glm::vec3(piece[a]), glm::vec3(piece[b]), glm::vec3(piece[c])};
        if (!(geometry::Area(t) > min_area)) return;
        extra.push_back({first + a, first + b, first + c, first + c});
        extra_material.push_back(material);
      };
      for (uint32_t i = 1; i + 1 < piece.size();) {
        if (i + 2 < piece.size()) {
          std::array<glm::vec3, 4> q{glm::vec3(piece[0]), glm::vec3(piece[i]), glm::vec3(piece[i + 1]),
                                     glm::vec3(piece[i + 2])};
          if (geometry::IsPlanarConvexQuad(q)) {
            extra.push_back({first, first + i, first + i + 1, first + i + 2});
            extra_material.push_back(material);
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
  size_t out = 0;
  for (size_t p = 0; p < count; ++p) {
    if (removed[p]) continue;
    scene.polygons[out] = scene.polygons[p];
    scene.polygon_material[out] = scene.polygon_material[p];
    ++out;
  }
  scene.polygons.resize(out);
  scene.polygon_material.resize(out);
  scene.polygons.insert(scene.polygons.end(), extra.begin(), extra.end());
  scene.polygon_material.insert(scene.polygon_material.end(), extra_material.begin(), extra_material.end());
  return extra.size();
}

}  // namespace hrad::cutting
