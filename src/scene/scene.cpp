#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/polygon.h"
#include "hrad/scene.h"
#include "scene/coplanar_overlaps.h"
#include "scene/pierced_polygons.h"

namespace hrad {

size_t Scene::GeometryBytes() const {
  return positions.capacity() * sizeof(glm::vec3) + polygons.capacity() * sizeof(PolygonIndices) +
         polygon_material.capacity() * sizeof(uint32_t);
}

namespace {

bool Finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::string Vec(glm::vec3 v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", static_cast<double>(v.x), static_cast<double>(v.y),
                static_cast<double>(v.z));
  return buf;
}

Status CheckMaterial(const Material& m, size_t i, const std::string& source) {
  const std::string what = source + ": material " + std::to_string(i) + " '" + m.name + "'";
  for (int c = 0; c < 3; ++c) {
    if (!(m.reflectance[c] >= 0.f && m.reflectance[c] < 1.f))
      return Status::InvalidInput(what + ": reflectance " + Vec(m.reflectance) +
                                  " outside [0, 1) (a diffuse surface must absorb some light)");
    if (!(m.emission[c] >= 0.f) || !std::isfinite(m.emission[c]))
      return Status::InvalidInput(what + ": emission " + Vec(m.emission) + " is negative or not finite");
  }
  return Status::Ok();
}

}  // namespace

Status ValidateScene(Scene& scene, const std::string& source, ValidationReport* report, CuttingRepairs cutting) {
  ValidationReport local;
  ValidationReport& rep = report ? *report : local;

  // Errors first: nothing is changed unless the whole scene is acceptable.
  if (scene.polygon_material.size() != scene.polygons.size())
    return Status::Internal(source + ": polygon and material arrays differ in length");
  for (size_t i = 0; i < scene.materials.size(); ++i)
    HRAD_RETURN_IF_ERROR(CheckMaterial(scene.materials[i], i, source));
  for (size_t v = 0; v < scene.positions.size(); ++v)
    if (!Finite(scene.positions[v]))
      return Status::InvalidInput(source + ": vertex " + std::to_string(v) + " has a non-finite coordinate " +
                                  Vec(scene.positions[v]));
  const size_t nv = scene.positions.size();
  for (size_t p = 0; p < scene.polygons.size(); ++p) {
    for (uint32_t idx : scene.polygons[p])
      if (idx >= nv)
        return Status::InvalidInput(source + ": polygon " + std::to_string(p) + " uses vertex " +
                                    std::to_string(idx) + " but there are only " + std::to_string(nv));
    if (scene.polygon_material[p] >= scene.materials.size())
      return Status::InvalidInput(source + ": polygon " + std::to_string(p) + " uses material " +
                                  std::to_string(scene.polygon_material[p]) + " but there are only " +
                                  std::to_string(scene.materials.size()));
  }
  for (const Camera& c : scene.cameras)
    if (!Finite(c.eye) || !Finite(c.target) || !Finite(c.up) || !(c.yfov > 0.f && c.yfov < 3.14f) ||
        !(c.aspect > 0.f) || !std::isfinite(c.aspect))
      return Status::InvalidInput(source + ": camera '" + c.name + "' is not finite or has a bad field of view");

  // Scale for "zero" area: below float resolution of the scene's extent.
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const auto& p : scene.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const double diag = scene.positions.empty() ? 0.0 : glm::length(glm::dvec3(hi) - glm::dvec3(lo));
  const double min_area = 1e-14 * diag * diag;

  // Repairs: compact in place, keeping order.
  size_t out = 0;
  std::vector<PolygonIndices> split_extra;
  std::vector<uint32_t> split_extra_mat;
  for (size_t p = 0; p < scene.polygons.size(); ++p) {
    PolygonIndices idx = scene.polygons[p];
    const uint32_t mat = scene.polygon_material[p];
    std::array<glm::vec3, 4> c = scene.Corners(p);
    const bool quad = idx[3] != idx[2];
    const double area = geometry::Area(std::span<const glm::vec3>(c.data(), quad ? 4 : 3));
    if (!(area > min_area) || area == 0.0) {
      ++rep.dropped_zero_area;
      continue;
    }
    if (quad && !geometry::IsPlanarConvexQuad(c)) {
      // Split along the diagonal that gives the better-shaped pair; each half
      // that is itself degenerate is dropped.
      ++rep.split_nonplanar_quads;
      const double d02 = glm::length(glm::dvec3(c[2] - c[0])), d13 = glm::length(glm::dvec3(c[3] - c[1]));
      PolygonIndices t1, t2;
      if (d02 <= d13) {
        t1 = {idx[0], idx[1], idx[2], idx[2]}, t2 = {idx[0], idx[2], idx[3], idx[3]};
      } else {
        t1 = {idx[0], idx[1], idx[3], idx[3]}, t2 = {idx[1], idx[2], idx[3], idx[3]};
      }
      auto tri_area = [&](const PolygonIndices& t) {
        std::array<glm::vec3, 3> tc{scene.positions[t[0]], scene.positions[t[1]], scene.positions[t[2]]};
        return geometry::Area(tc);
      };
      bool keep1 = tri_area(t1) > min_area, keep2 = tri_area(t2) > min_area;
      if (keep1) {
        scene.polygons[out] = t1, scene.polygon_material[out] = mat, ++out;
      }
      if (keep2) {
        if (keep1) {
          split_extra.push_back(t2), split_extra_mat.push_back(mat);
        } else {
          scene.polygons[out] = t2, scene.polygon_material[out] = mat, ++out;
        }
      }
      continue;
    }
    scene.polygons[out] = idx;
    scene.polygon_material[out] = mat;
    ++out;
  }
  scene.polygons.resize(out);
  scene.polygon_material.resize(out);
  scene.polygons.insert(scene.polygons.end(), split_extra.begin(), split_extra.end());
  scene.polygon_material.insert(scene.polygon_material.end(), split_extra_mat.begin(), split_extra_mat.end());

  if (cutting == CuttingRepairs::kOn) {
    // Coplanar overlaps, within the distance the visibility cannot tell
    // apart (VisibilityOptions::relative_offset).
    const CoplanarOverlapReport overlaps = ResolveCoplanarOverlaps(scene, 1e-5 * diag);
    rep.cut_coplanar_overlaps = overlaps.cut - overlaps.cut_by_cover;
    rep.cut_covered = overlaps.cut_by_cover;
    if (overlaps.cut && overlaps.covers < overlaps.pairs)
      rep.warnings.push_back(source + ": " + std::to_string(overlaps.pairs - overlaps.covers) +
                             " pair(s) of polygons overlap in one plane: the larger one(s) cut around the smaller, so "
                             "that their shared area reflects once");
    if (overlaps.covers)
      rep.warnings.push_back(source + ": " + std::to_string(overlaps.covers) +
                             " polygon(s) lie just in front of another facing the same way (a light under a ceiling, "
                             "a rug on a floor): the one behind cut around it, the dark cavity it covered left out");
    if (overlaps.cut)
      rep.warnings.back() += " (" + std::to_string(overlaps.cut) + " polygon(s) cut into " +
                             std::to_string(overlaps.pieces) + " piece(s) in all)";
    // Polygons that pass through a wall, cut along it (after the overlaps,
    // so that a duplicated wall counts once).
    const PiercedPolygonReport pierced = CutPiercedPolygons(scene, 1e-5 * diag);
    rep.cut_pierced_polygons = pierced.pierced;
    if (pierced.pierced)
      rep.warnings.push_back(source + ": " + std::to_string(pierced.pierced) +
                             " polygon(s) pass through another's plane where polygons there bar the way: cut along " +
                             std::to_string(pierced.planes) + " plane(s) into " + std::to_string(pierced.pieces) +
                             " piece(s), so that no element lies on both sides");
  }
  if (rep.dropped_zero_area)
    rep.warnings.push_back(source + ": dropped " + std::to_string(rep.dropped_zero_area) + " zero-area polygon(s)");
  if (rep.split_nonplanar_quads)
    rep.warnings.push_back(source + ": split " + std::to_string(rep.split_nonplanar_quads) +
                           " non-planar or non-convex quad(s) into triangles");
  return Status::Ok();
}

}  // namespace hrad
