// GltfStreamWriter: writes a scene to .glb or .gltf chunk by chunk, so a scene
// far larger than memory (a 20 M-polygon hall) can be written while only the
// current chunk and the small JSON metadata are held.
//
// Layout of what it writes (doc/gltf.md):
//  - one buffer; per chunk one bufferView + accessor of FLOAT VEC3 positions
//    (then, if given, of the _RADIOSITY and COLOR_0 attributes) and, per
//    material used in the chunk, one bufferView + accessor of
//    UNSIGNED_INT indices (one TRIANGLES primitive per material);
//  - one mesh and one node per chunk, then one node per camera;
//  - a quad (v0 v1 v2 v3) as the two consecutive triangles (v0 v1 v2),
//    (v0 v2 v3), which LoadScene merges back;
//  - materials equal across chunks (name, reflectance, emission) written once.
//
// Binary data goes straight to a temporary file beside the output. Finish()
// assembles the output under `path + ".tmp"` and renames it over `path`, so an
// existing file is never half-overwritten. Without a successful Finish() (an
// error, or destruction) every temporary file is removed and `path` is left
// as it was. Output is deterministic: the same calls give the same bytes.
//
// A chunk may carry per-vertex attributes (ChunkAttributes), written as
// FLOAT VEC3 accessors on every primitive of that chunk; a chunk without them
// is written exactly as before.
//
// The first error is sticky: every later call returns it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "scene/scene_sink.h"

namespace hrad {

// Per-vertex attributes of a chunk, indexed like Scene::positions; each is
// either empty (not written) or one value per position.
struct ChunkAttributes {
  std::vector<glm::vec3> radiosity;  // written as _RADIOSITY (W/m^2, linear RGB)
  std::vector<glm::vec3> color;      // written as COLOR_0 (linear RGB in [0, 1])
};

class GltfStreamWriter final : public SceneSink {
 public:
  // `path` must end in .glb or .gltf. For .gltf the binary buffer goes to
  // NAME.bin beside it (NAME = the file name without extension).
  static Expected<std::unique_ptr<GltfStreamWriter>> Create(const std::string& path);
  ~GltfStreamWriter() override;
  GltfStreamWriter(const GltfStreamWriter&) = delete;
  GltfStreamWriter& operator=(const GltfStreamWriter&) = delete;

  // REQUIRES: `chunk` is self-contained (indices < its positions, material
  // indices < its materials); otherwise InvalidInput and nothing is written.
  // The chunk's cameras are recorded as by AddCamera.
  Status AddChunk(const std::string& name, const Scene& chunk) override;
  // As above, with per-vertex attributes. REQUIRES: each attribute is empty
  // or has chunk.positions.size() finite values; otherwise InvalidInput.
  Status AddChunk(const std::string& name, const Scene& chunk, const ChunkAttributes& attributes);
  Status AddCamera(const Camera& camera) override;
  // Writes the JSON, assembles the file and renames it into place. Call once;
  // every call after it fails.
  Status Finish();

 private:
  enum class Format { kGlb, kGltf };
  GltfStreamWriter(std::string path, Format format, std::string bin_temp_path, std::string bin_final_path,
                   std::FILE* bin);

  // Appends bytes to the binary buffer; returns the offset they start at.
  Expected<uint64_t> WriteBinary(const void* data, size_t bytes);
  // Adds a bufferView + accessor over `count` elements just written at `offset`.
  int AddAccessor(uint64_t offset, uint64_t bytes, size_t count, int component_type, const char* type,
                  nlohmann::json extra);
  uint32_t MaterialIndex(const Material& m);
  nlohmann::json BuildJson() const;
  Status WriteGlb(const std::string& json_text);
  Status WriteGltf(const std::string& json_text);
  Status Fail(Status s);
  void RemoveTemporaries();

  using MaterialKey = std::tuple<std::string, float, float, float, float, float, float>;

  std::string path_;
  Format format_;
  std::string bin_temp_path_;   // where binary data is streamed to
  std::string bin_final_path_;  // .gltf only: NAME.bin beside the output
  std::FILE* bin_ = nullptr;
  uint64_t bin_size_ = 0;
  bool finished_ = false;
  bool out_tmp_created_ = false;  // path_ + ".tmp" is ours to remove
  Status error_;

  nlohmann::json nodes_ = nlohmann::json::array();
  nlohmann::json meshes_ = nlohmann::json::array();
  nlohmann::json accessors_ = nlohmann::json::array();
  nlohmann::json buffer_views_ = nlohmann::json::array();
  std::vector<Material> materials_;
  std::map<MaterialKey, uint32_t> material_index_;
  std::vector<Camera> cameras_;
};

}  // namespace hrad
