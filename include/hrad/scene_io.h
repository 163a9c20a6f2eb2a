// Reading and writing scenes. The format follows the file name's extension:
// .gltf (JSON with external or embedded buffers) or .glb (binary glTF 2.0);
// .mgf (Materials and Geometry Format 2.0, read only; src/scene/mgf_reader.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hrad/scene.h"
#include "hrad/status.h"

namespace hrad {

class Progress;

struct LoadOptions {
  // Merge consecutive coplanar triangles of one primitive that share an edge
  // and form a planar convex quad into one quad polygon (the hierarchy
  // subdivides quads better than triangle pairs).
  bool merge_quads = true;
  Progress* progress = nullptr;
  // MGF: segments around a tessellated sph, cyl, cone, ring or torus (a
  // sphere gets half as many rings, a torus half as many around its tube).
  uint32_t mgf_segments = 16;
  // MGF: clip a reflectance outside [0, 1) to [0, 0.999] with a warning
  // naming the material, instead of refusing the file.
  bool clip_reflectance = false;
  // MGF: materials are two-sided unless they say `sides 1` (MGF's default),
  // and hrad's surfaces are one-sided, so a two-sided surface is read as two
  // back-to-back polygons. This reads every surface one-sided instead (as
  // its vertices wind), halving such scenes.
  bool mgf_one_sided = false;
  // glTF: if set, filled with the per-vertex `_RADIOSITY` attribute of a lit
  // scene written by hrad (indexed like Scene::positions); every primitive
  // must carry it (FLOAT VEC3, one per POSITION).
  std::vector<glm::vec3>* vertex_radiosity = nullptr;
  // With vertex_radiosity: a scene none of whose primitives carries
  // _RADIOSITY (or an MGF scene) is read with the vector left empty, not
  // refused (a viewer that shows a lit scene lit and any other one plain).
  // One where some primitives carry it and others do not is still refused.
  bool vertex_radiosity_optional = false;
  // ValidateScene's repairs that cut polygons into pieces (the overlaps and
  // the pierced polygons). Off for a lit scene whatever this says (see
  // ValidateScene); tests of the readers turn it off to see the file as
  // written.
  CuttingRepairs cutting_repairs = CuttingRepairs::kOn;
  // .glb: the BIN chunk is not loaded whole but read from the file through a
  // window of this many bytes (raised to 64 if smaller; tests use small ones).
  size_t glb_window_bytes = size_t{4} << 20;
  // A load that makes more polygons than this fails (InvalidInput naming the
  // file), checked as they are made, so a small file that describes a huge
  // scene (MGF arrays of arrays, glTF nodes sharing a mesh) is refused before
  // it takes the memory. The fuzz targets set it; the default is the 32-bit
  // polygon ids' limit.
  uint64_t max_polygons = UINT32_MAX;
  // MGF: a load that reads more entities than this fails, each replay by an
  // array or include counted (10^6 instances of a block that makes no
  // polygons is work max_polygons does not bound). The fuzz target sets it.
  uint64_t mgf_max_entities = UINT64_MAX;
};

struct LoadReport {
  size_t merged_quads = 0;
  std::vector<std::string> warnings;  // e.g. skipped point/line primitives, repairs by ValidateScene
};

// Loads and validates (ValidateScene) a scene. Errors name the file and the
// problem: missing or unreadable file, truncated or malformed glTF/JSON,
// missing buffer, accessor of the wrong type or out of its buffer, index out
// of range, non-finite value, bad material. Never crashes on bad bytes.
Expected<Scene> LoadScene(const std::string& path, const LoadOptions& options = {}, LoadReport* report = nullptr);

// Writes a scene (.gltf or .glb by extension). The file is written to a
// temporary name beside it and renamed, so an existing file is never left
// half-overwritten. Quads are written as two triangles (v0 v1 v2, v0 v2 v3).
Status SaveScene(const Scene& scene, const std::string& path);

}  // namespace hrad
