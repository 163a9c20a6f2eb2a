// LoadScene: glTF 2.0 (.glb, .gltf) into a Scene.
//
// tinygltf parses the JSON and loads buffers and images; everything read from
// its Model afterwards is checked here (indices, types, byte ranges), because
// tinygltf 2.7 leaves most of that to the caller. A .glb is opened as a
// GlbFile (scene/glb_file.h): its container is checked there (tinygltf 2.7
// accepts a BIN chunk that extends up to 8 bytes past the end of the file),
// tinygltf gets only the JSON, and accessors of the BIN chunk are read from
// the file through a bounded window. Geometry is collected in BlockArrays and
// moved into exactly sized arrays at the end, so the peak memory of a load is
// about the Scene it returns (doc/gltf.md, "Memory of a load").
#include <malloc.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <glm/gtc/quaternion.hpp>

#include "geometry/polygon.h"
#include "scene/block_array.h"
#include "scene/glb_file.h"
#include "scene/mgf_reader.h"
#include "util/path.h"
#include "hrad/scene_io.h"
#include "util/progress.h"

namespace hrad {

namespace {

namespace fs = std::filesystem;

std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

// ---------------------------------------------------------------------------
// Reading the file and handing it to tinygltf.

Expected<std::vector<unsigned char>> ReadFile(const std::string& path) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return Status::IoError(path + ": cannot open: file does not exist");
  if (fs::is_directory(st)) return Status::IoError(path + ": cannot open: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(path + ": cannot open: " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::streamoff>(in.tellg());
  if (size < 0) return Status::IoError(path + ": cannot read its size");
  if (size == 0) return Status::Corrupt(path + ": file is empty");
  if (static_cast<uint64_t>(size) > std::numeric_limits<uint32_t>::max())
    return Status::Unsupported(path + ": file is larger than 4 GiB (the limit of glTF and tinygltf)");
  std::vector<unsigned char> bytes(static_cast<size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) return Status::IoError(path + ": read failed");
  return bytes;
}

// What the Extractor reads: tinygltf's model and, for a .glb, the file whose
// BIN chunk holds the buffers tinygltf was not given.
struct Parsed {
  tinygltf::Model model;
  std::unique_ptr<GlbFile> glb;
  std::vector<int64_t> bin_buffer_length;  // per buffer: its length if in the BIN chunk, else -1
};

Expected<Parsed> ParseWithTinyGltf(const std::string& path, const LoadOptions& options, LoadReport& report) {
  const bool binary = HasExtension(path, ".glb");
  Parsed parsed;
  std::vector<unsigned char> bytes;
  if (binary) {
    // Header, chunk table and JSON only; the BIN chunk stays in the file.
    auto glb = GlbFile::Open(path, options.glb_window_bytes);
    if (!glb.ok()) return glb.status();
    parsed.glb = std::move(*glb);
    auto input = parsed.glb->SplitForTinyGltf();
    if (!input.ok()) return input.status();
    bytes = std::move(input->image);
    if (!input->whole_file) parsed.bin_buffer_length = std::move(input->bin_buffer_length);
  } else {
    auto file = ReadFile(path);
    if (!file.ok()) return file.status();
    bytes = std::move(*file);
  }

  tinygltf::TinyGLTF loader;
  std::string err, warn;
  bool ok = false;
  try {
    const std::string base_dir = fs::path(path).parent_path().string();
    const auto size = static_cast<unsigned int>(bytes.size());
    if (binary) {
      ok = loader.LoadBinaryFromMemory(&parsed.model, &err, &warn, bytes.data(), size, base_dir);
    } else {
      ok = loader.LoadASCIIFromString(&parsed.model, &err, &warn, reinterpret_cast<const char*>(bytes.data()), size,
                                      base_dir);
    }
  } catch (const std::exception& e) {
    // tinygltf 2.7 can throw on some malformed input (e.g. an empty buffer
    // in a .glb reaches vector::at(0)).
    return Status::Corrupt(path + ": malformed glTF (tinygltf threw: " + e.what() + ")");
  }
  if (!warn.empty()) report.warnings.push_back(path + ": tinygltf: " + Trim(warn));
  if (!ok) return Status::Corrupt(path + ": malformed glTF: tinygltf: " + Trim(err.empty() ? "unknown error" : err));
  parsed.bin_buffer_length.resize(parsed.model.buffers.size(), -1);
  return parsed;
}

// ---------------------------------------------------------------------------
// Accessors: checked views into buffers.

// A checked view of an accessor's elements: every element lies inside its
// buffer view and buffer. Elements come from memory (`base`, a buffer tinygltf
// loaded) or from the BIN chunk of `glb` at `bin_offset`, through its window;
// they are read with memcpy (no alignment assumed). After reading from `glb`,
// check its status().
struct AccessorView {
  const unsigned char* base = nullptr;
  GlbFile* glb = nullptr;
  uint64_t bin_offset = 0;
  size_t stride = 0;
  size_t element_size = 0;
  size_t count = 0;
  int component_type = 0;

  const unsigned char* Element(size_t i) const {
    if (glb) return glb->Bin(bin_offset + uint64_t{i} * stride, element_size);
    return base + i * stride;
  }
  glm::vec3 Vec3(size_t i) const {
    glm::vec3 v;
    std::memcpy(&v, Element(i), sizeof v);
    return v;
  }
  uint32_t Index(size_t i) const {
    const unsigned char* p = Element(i);
    switch (component_type) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return v;
      }
      default: {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
    }
  }
};

// The vertex indices of a primitive in order: an index accessor's, or 0, 1,
// 2, ... without one.
struct IndexSequence {
  const AccessorView* view = nullptr;
  size_t count = 0;
  uint32_t operator[](size_t i) const { return view ? view->Index(i) : static_cast<uint32_t>(i); }
};

enum class AccessorRole { kPosition, kIndices, kVec3 };

const char* TypeName(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown type";
  }
}

const char* ComponentName(int c) {
  switch (c) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT: return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return "DOUBLE";
    default: return "unknown component type";
  }
}

size_t IndexComponentSize(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return 4;
    default: return 0;
  }
}

std::string Range(uint64_t begin, uint64_t end) { return std::to_string(begin) + ".." + std::to_string(end); }

// ---------------------------------------------------------------------------
// The extraction: model -> scene, one node instance at a time.

class Extractor {
 public:
  Extractor(const std::string& path, Parsed& parsed, const LoadOptions& options, LoadReport& report)
      : path_(path),
        model_(parsed.model),
        glb_(parsed.glb.get()),
        bin_buffer_length_(parsed.bin_buffer_length),
        options_(options),
        report_(report) {}

  Expected<Scene> Run();

 private:
  Status Fail(const std::string& what) const { return Status::InvalidInput(path_ + ": " + what); }
  Expected<std::vector<int>> RootNodes() const;
  Expected<glm::dmat4> LocalTransform(int node_index) const;
  Status VisitNodes(const std::vector<int>& roots);
  // Every mesh, accessor and buffer view's references in range, used by
  // the scene or not (a validator's view: a file that names accessor 7
  // of one is broken even where no node uses that mesh).
  Status CheckReferences() const;
  Status AddMesh(int mesh_index, const glm::dmat4& world);
  Status AddPrimitive(int mesh_index, int prim_index, const glm::dmat4& world,
                      std::map<int, uint32_t>& vertex_base);
  Status AddCamera(int node_index, const glm::dmat4& world);
  Expected<AccessorView> Accessor(int index, AccessorRole role, const std::string& role_name) const;
  // Where an accessor's `count` elements of `element_size` bytes lie: its
  // byte range inside its buffer view, the view's inside its buffer.
  // `what` names it in errors.
  Expected<AccessorView> Locate(const tinygltf::Accessor& a, size_t element_size, const std::string& what) const;
  Status CheckAccessorRanges() const;
  Status ReadStatus() const { return glb_ ? glb_->status() : Status::Ok(); }
  Status CheckIndices(const tinygltf::Primitive& prim, const IndexSequence& idx, size_t vertex_count,
                      const std::string& where) const;
  void AppendPolygons(const tinygltf::Primitive& prim, const IndexSequence& idx, uint32_t base, bool flip,
                      uint32_t material);
  Expected<uint32_t> MaterialIndex(int gltf_material);
  Expected<Material> ConvertMaterial(int index) const;
  Expected<glm::dvec3> TextureAverage(int texture_index, const std::string& where) const;

  const std::string& path_;
  const tinygltf::Model& model_;
  GlbFile* glb_;                                  // null for a .gltf
  const std::vector<int64_t>& bin_buffer_length_;  // per buffer: length in glb_'s BIN chunk, or -1
  const LoadOptions& options_;
  LoadReport& report_;
  Scene scene_;  // materials and cameras; the geometry is collected below
  BlockArray<glm::vec3> positions_;
  BlockArray<PolygonIndices> polygons_;
  BlockArray<uint32_t> polygon_material_;
  BlockArray<glm::vec3> radiosity_;  // for options_.vertex_radiosity
  size_t lit_primitives_ = 0, unlit_primitives_ = 0;  // with and without _RADIOSITY
  std::map<int, uint32_t> material_of_gltf_;  // glTF material (-1: none) -> scene material
  size_t skipped_primitives_ = 0;
  size_t primitives_done_ = 0;
};

Expected<AccessorView> Extractor::Accessor(int index, AccessorRole role, const std::string& role_name) const {
  const std::string what = "accessor " + std::to_string(index) + " (" + role_name + ")";
  if (index < 0 || static_cast<size_t>(index) >= model_.accessors.size())
    return Fail(what + ": no such accessor (there are " + std::to_string(model_.accessors.size()) + ")");
  const tinygltf::Accessor& a = model_.accessors[static_cast<size_t>(index)];

  // Type and component type.
  size_t element_size = 0;
  if (role == AccessorRole::kPosition || role == AccessorRole::kVec3) {
    if (a.type != TINYGLTF_TYPE_VEC3 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
      return Fail(what + ": is " + ComponentName(a.componentType) + " " + TypeName(a.type) + ", " +
                  (role == AccessorRole::kPosition ? "POSITION" : "it") + " must be FLOAT VEC3");
    element_size = 12;
  } else {
    element_size = IndexComponentSize(a.componentType);
    if (a.type != TINYGLTF_TYPE_SCALAR || element_size == 0)
      return Fail(what + ": is " + ComponentName(a.componentType) + " " + TypeName(a.type) +
                  ", indices must be an UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT SCALAR (bad component type)");
  }
  if (a.sparse.isSparse) return Status::Unsupported(path_ + ": " + what + ": sparse accessors are not supported");
  return Locate(a, element_size, what);
}

Expected<AccessorView> Extractor::Locate(const tinygltf::Accessor& a, size_t element_size, const std::string& what) const {
  if (a.count == 0) return AccessorView{nullptr, nullptr, 0, element_size, element_size, 0, a.componentType};

  // Byte range: accessor inside its buffer view, buffer view inside its buffer.
  if (a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= model_.bufferViews.size())
    return Fail(what + ": buffer view " + std::to_string(a.bufferView) + " does not exist (there are " +
                std::to_string(model_.bufferViews.size()) + ")");
  const tinygltf::BufferView& view = model_.bufferViews[static_cast<size_t>(a.bufferView)];
  const std::string view_name = "buffer view " + std::to_string(a.bufferView);
  if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model_.buffers.size())
    return Fail(what + ": " + view_name + " uses buffer " + std::to_string(view.buffer) + ", which does not exist");
  const size_t buffer_index = static_cast<size_t>(view.buffer);
  const bool in_bin = buffer_index < bin_buffer_length_.size() && bin_buffer_length_[buffer_index] >= 0;
  const size_t buffer_size =
      in_bin ? static_cast<size_t>(bin_buffer_length_[buffer_index]) : model_.buffers[buffer_index].data.size();
  const size_t stride = view.byteStride != 0 ? view.byteStride : element_size;
  if (stride < element_size)
    return Fail(what + ": " + view_name + " byte stride " + std::to_string(stride) + " is less than the element size " +
                std::to_string(element_size));
  if (view.byteOffset > buffer_size || view.byteLength > buffer_size - view.byteOffset)
    return Fail(what + ": " + view_name + " byte range " + Range(view.byteOffset, uint64_t{view.byteOffset} + view.byteLength) +
                " exceeds buffer " + std::to_string(view.buffer) + " (length " + std::to_string(buffer_size) + ")");
  // (count - 1) * stride can overflow only if count is absurd: bound it first.
  const bool fits = a.byteOffset <= view.byteLength && (a.count - 1) <= (view.byteLength - a.byteOffset) / stride &&
                    a.byteOffset + (a.count - 1) * stride + element_size <= view.byteLength;
  if (!fits) {
    const long double end = static_cast<long double>(a.byteOffset) +
                            static_cast<long double>(stride) * static_cast<long double>(a.count - 1) +
                            static_cast<long double>(element_size);
    return Fail(what + ": byte range " + std::to_string(a.byteOffset) + ".." +
                std::to_string(static_cast<unsigned long long>(std::min(end, 1.8e19L))) + " exceeds " + view_name +
                " (length " + std::to_string(view.byteLength) + ")");
  }
  const size_t offset = view.byteOffset + a.byteOffset;
  if (in_bin) return AccessorView{nullptr, glb_, offset, stride, element_size, a.count, a.componentType};
  return AccessorView{model_.buffers[buffer_index].data.data() + offset, nullptr, 0, stride, element_size, a.count,
                      a.componentType};
}

// Checks a primitive's vertex indices against vertex_count and their number
// against its mode (TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN), reading them
// once in order; AppendPolygons reads them again.
Status Extractor::CheckIndices(const tinygltf::Primitive& prim, const IndexSequence& idx, size_t vertex_count,
                               const std::string& where) const {
  if (idx.view) {
    for (size_t i = 0; i < idx.count; ++i) {
      const uint32_t v = idx[i];
      if (v >= vertex_count) {
        HRAD_RETURN_IF_ERROR(ReadStatus());
        return Fail("accessor " + std::to_string(prim.indices) + " (indices of " + where + "): vertex index " +
                    std::to_string(v) + " at position " + std::to_string(i) + " is out of range (POSITION has " +
                    std::to_string(vertex_count) + " vertices)");
      }
    }
    HRAD_RETURN_IF_ERROR(ReadStatus());
  } else if (vertex_count > std::numeric_limits<uint32_t>::max()) {
    return Fail(where + ": more than 2^32 vertices");
  }
  switch (prim.mode) {
    case TINYGLTF_MODE_TRIANGLES:
      if (idx.count % 3 != 0)
        return Fail(where + ": TRIANGLES with " + std::to_string(idx.count) + " indices, not a multiple of 3");
      return Status::Ok();
    case TINYGLTF_MODE_TRIANGLE_STRIP:
    case TINYGLTF_MODE_TRIANGLE_FAN:
      return Status::Ok();
    default:
      return Fail(where + ": unknown primitive mode " + std::to_string(prim.mode));
  }
}

// Appends a checked primitive's triangles (vertex indices offset by `base`,
// winding reversed if `flip`), each index read once, in order. Strip and fan
// triangles keep the first triangle's winding; strip triangles with a
// repeated index (stitching) are dropped. A consecutive pair of triangles is
// merged into one quad where they share an edge (in opposite directions, so
// the winding agrees) and the four corners form a planar convex quad: a
// writer's quad (v0 v1 v2), (v0 v2 v3) comes back as (v0 v1 v2 v3).
void Extractor::AppendPolygons(const tinygltf::Primitive& prim, const IndexSequence& idx, uint32_t base, bool flip,
                               uint32_t material) {
  using Tri = std::array<uint32_t, 3>;
  const auto& pos = positions_;
  auto merge = [&](const Tri& t1, const Tri& t2) -> std::optional<PolygonIndices> {
    for (int e = 0; e < 3; ++e) {
      // t1 rotated to (p q r): its edge r -> p is the candidate shared edge.
      const uint32_t r = t1[static_cast<size_t>(e)], p = t1[static_cast<size_t>((e + 1) % 3)],
                     q = t1[static_cast<size_t>((e + 2) % 3)];
      for (int f = 0; f < 3; ++f) {
        if (t2[static_cast<size_t>(f)] != p || t2[static_cast<size_t>((f + 1) % 3)] != r) continue;
        const uint32_t s = t2[static_cast<size_t>((f + 2) % 3)];
        if (s == p || s == q || s == r) return std::nullopt;
        const std::array<glm::vec3, 4> c{pos[p], pos[q], pos[r], pos[s]};
        if (geometry::IsPlanarConvexQuad(c)) return PolygonIndices{p, q, r, s};
        return std::nullopt;
      }
    }
    return std::nullopt;
  };
  auto add = [&](const PolygonIndices& poly) {
    polygons_.push_back(poly);
    polygon_material_.push_back(material);
  };
  // One triangle of the primitive; the previous one waits for a merge.
  std::optional<Tri> pending;
  auto emit = [&](Tri t) {
    for (auto& v : t) v += base;
    if (flip) std::swap(t[1], t[2]);
    if (!options_.merge_quads) return add({t[0], t[1], t[2], t[2]});
    if (!pending) {
      pending = t;
      return;
    }
    if (auto quad = merge(*pending, t)) {
      add(*quad);
      ++report_.merged_quads;
      pending.reset();
      return;
    }
    add({(*pending)[0], (*pending)[1], (*pending)[2], (*pending)[2]});
    pending = t;
  };
  const size_t n = idx.count;
  if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
    for (size_t i = 0; i + 2 < n; i += 3) {
      const uint32_t a = idx[i], b = idx[i + 1], c = idx[i + 2];
      emit({a, b, c});
    }
  } else if (n >= 3) {
    uint32_t first = idx[0], prev = idx[1];
    for (size_t i = 2; i < n; ++i) {
      const uint32_t next = idx[i];
      if (prim.mode == TINYGLTF_MODE_TRIANGLE_FAN) {
        emit({first, prev, next});
      } else {
        // Strip triangle i - 2 is (first, prev, next), odd ones reversed.
        const Tri t = (i - 2) % 2 == 0 ? Tri{first, prev, next} : Tri{first, next, prev};
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) emit(t);
        first = prev;
      }
      prev = next;
    }
  }
  if (pending) add({(*pending)[0], (*pending)[1], (*pending)[2], (*pending)[2]});
}

// sRGB transfer function, decoded (IEC 61966-2-1).
double SrgbToLinear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

// Mean linear RGB of a texture's image (the texture is sRGB-encoded, as
// glTF's baseColorTexture is).
Expected<glm::dvec3> Extractor::TextureAverage(int texture_index, const std::string& where) const {
  if (texture_index < 0 || static_cast<size_t>(texture_index) >= model_.textures.size())
    return Fail(where + ": baseColorTexture " + std::to_string(texture_index) + " does not exist");
  const int source = model_.textures[static_cast<size_t>(texture_index)].source;
  if (source < 0 || static_cast<size_t>(source) >= model_.images.size())
    return Fail(where + ": texture " + std::to_string(texture_index) + " has no image (source " +
                std::to_string(source) + ")");
  const tinygltf::Image& img = model_.images[static_cast<size_t>(source)];
  const int bytes_per_channel = img.bits == 16 ? 2 : img.bits == 8 ? 1 : 0;
  const uint64_t pixels = img.width > 0 && img.height > 0 ? uint64_t(img.width) * uint64_t(img.height) : 0;
  if (bytes_per_channel == 0 || img.component < 1 || img.component > 4 || pixels == 0 ||
      img.image.size() != pixels * uint64_t(img.component) * uint64_t(bytes_per_channel))
    return Fail(where + ": image " + std::to_string(source) + " has no decoded pixels of 8 or 16 bits");

  // Decode each 8- or 16-bit channel value once through a table.
  const size_t levels = bytes_per_channel == 1 ? 256 : 65536;
  std::vector<double> linear(levels);
  for (size_t v = 0; v < levels; ++v) linear[v] = SrgbToLinear(static_cast<double>(v) / static_cast<double>(levels - 1));
  auto channel = [&](uint64_t px, int c) {
    const size_t at = static_cast<size_t>((px * uint64_t(img.component) + uint64_t(c)) * uint64_t(bytes_per_channel));
    uint16_t v = img.image[at];
    if (bytes_per_channel == 2) std::memcpy(&v, &img.image[at], 2);
    return linear[v];
  };
  glm::dvec3 sum(0.0);
  const int rgb = img.component >= 3 ? 3 : 1;  // grey (+alpha) images repeat one channel
  for (uint64_t px = 0; px < pixels; ++px)
    for (int c = 0; c < 3; ++c) sum[c] += channel(px, rgb == 3 ? c : 0);
  return sum / static_cast<double>(pixels);
}

// reflectance = baseColorFactor.rgb x mean(baseColorTexture);
// emission E = pi x emissiveFactor x emissiveStrength (glTF stores radiance).
Expected<Material> Extractor::ConvertMaterial(int index) const {
  const tinygltf::Material& gm = model_.materials[static_cast<size_t>(index)];
  const std::string where = "material " + std::to_string(index) + " '" + gm.name + "'";
  Material m;
  m.name = gm.name;
  const auto& pbr = gm.pbrMetallicRoughness;
  if (pbr.baseColorFactor.size() != 4)
    return Fail(where + ": baseColorFactor has " + std::to_string(pbr.baseColorFactor.size()) + " numbers, not 4");
  glm::dvec3 base(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2]);
  if (pbr.baseColorTexture.index >= 0) {
    auto avg = TextureAverage(pbr.baseColorTexture.index, where);
    if (!avg.ok()) return avg.status();
    base *= *avg;
  }
  if (gm.emissiveFactor.size() != 3)
    return Fail(where + ": emissiveFactor has " + std::to_string(gm.emissiveFactor.size()) + " numbers, not 3");
  double strength = 1.0;
  if (auto it = gm.extensions.find("KHR_materials_emissive_strength"); it != gm.extensions.end()) {
    const tinygltf::Value& s = it->second.Get("emissiveStrength");
    if (s.IsNumber()) {
      strength = s.GetNumberAsDouble();
    } else if (s.Type() != tinygltf::NULL_TYPE) {
      return Fail(where + ": KHR_materials_emissive_strength.emissiveStrength is not a number");
    }
  }
  const glm::dvec3 radiance = glm::dvec3(gm.emissiveFactor[0], gm.emissiveFactor[1], gm.emissiveFactor[2]) * strength;
  m.reflectance = glm::vec3(base);
  m.emission = glm::vec3(std::numbers::pi * radiance);
  // ValidateScene checks the ranges (reflectance in [0, 1), emission >= 0).
  return m;
}

Expected<uint32_t> Extractor::MaterialIndex(int gltf_material) {
  if (auto it = material_of_gltf_.find(gltf_material); it != material_of_gltf_.end()) return it->second;
  Material m;
  if (gltf_material < 0) {
    m.name = "default";
    m.reflectance = glm::vec3(0.8f);
    report_.warnings.push_back(path_ + ": primitives without a material get a default diffuse one (reflectance 0.8)");
  } else {
    if (static_cast<size_t>(gltf_material) >= model_.materials.size())
      return Fail("material " + std::to_string(gltf_material) + " does not exist (there are " +
                  std::to_string(model_.materials.size()) + ")");
    auto converted = ConvertMaterial(gltf_material);
    if (!converted.ok()) return converted.status();
    m = std::move(*converted);
  }
  const uint32_t index = scene_.AddMaterial(std::move(m));
  material_of_gltf_[gltf_material] = index;
  return index;
}

Status Extractor::AddPrimitive(int mesh_index, int prim_index, const glm::dmat4& world,
                               std::map<int, uint32_t>& vertex_base) {
  const tinygltf::Primitive& prim =
      model_.meshes[static_cast<size_t>(mesh_index)].primitives[static_cast<size_t>(prim_index)];
  const std::string where = "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(prim_index);
  if (prim.mode >= TINYGLTF_MODE_POINTS && prim.mode <= TINYGLTF_MODE_LINE_STRIP) {
    ++skipped_primitives_;
    return Status::Ok();
  }
  auto pos_it = prim.attributes.find("POSITION");
  if (pos_it == prim.attributes.end()) return Fail(where + ": has no POSITION attribute");
  auto positions = Accessor(pos_it->second, AccessorRole::kPosition, "POSITION of " + where);
  if (!positions.ok()) return positions.status();
  std::optional<AccessorView> indices;
  if (prim.indices >= 0) {
    auto view = Accessor(prim.indices, AccessorRole::kIndices, "indices of " + where);
    if (!view.ok()) return view.status();
    indices = *view;
  }
  const IndexSequence idx{indices ? &*indices : nullptr, indices ? indices->count : positions->count};
  HRAD_RETURN_IF_ERROR(CheckIndices(prim, idx, positions->count, where));
  auto material = MaterialIndex(prim.material);
  if (!material.ok()) return material.status();

  // Vertices of one POSITION accessor are transformed and added once per node.
  auto [base_it, fresh] = vertex_base.emplace(pos_it->second, static_cast<uint32_t>(positions_.size()));
  if (fresh) {
    if (positions_.size() + positions->count > std::numeric_limits<uint32_t>::max())
      return Fail("more than 2^32 vertices in the scene");
    for (size_t i = 0; i < positions->count; ++i)
      positions_.push_back(glm::vec3(world * glm::dvec4(glm::dvec3(positions->Vec3(i)), 1.0)));
    HRAD_RETURN_IF_ERROR(ReadStatus());
    if (options_.vertex_radiosity) {
      auto rad_it = prim.attributes.find("_RADIOSITY");
      if (rad_it == prim.attributes.end() && !options_.vertex_radiosity_optional)
        return Fail(where + ": has no _RADIOSITY attribute (not a lit scene)");
      (rad_it == prim.attributes.end() ? unlit_primitives_ : lit_primitives_)++;
      if (lit_primitives_ > 0 && unlit_primitives_ > 0)
        return Fail(where + ": some primitives carry _RADIOSITY and others do not (a lit scene has it on all)");
      if (rad_it != prim.attributes.end()) {
        auto radiosity = Accessor(rad_it->second, AccessorRole::kVec3, "_RADIOSITY of " + where);
        if (!radiosity.ok()) return radiosity.status();
        if (radiosity->count != positions->count)
          return Fail(where + ": _RADIOSITY has " + std::to_string(radiosity->count) + " entries, POSITION " +
                      std::to_string(positions->count));
        for (size_t i = 0; i < radiosity->count; ++i) {
          const glm::vec3 b = radiosity->Vec3(i);
          if (!std::isfinite(b.x) || !std::isfinite(b.y) || !std::isfinite(b.z)) {
            HRAD_RETURN_IF_ERROR(ReadStatus());
            return Fail(where + ": _RADIOSITY entry " + std::to_string(i) + " is not finite");
          }
          radiosity_.push_back(b);
        }
        HRAD_RETURN_IF_ERROR(ReadStatus());
      }
    }
  }
  // A mirroring transform turns front faces into back faces: flip the winding.
  const bool flip = glm::determinant(glm::dmat3(world)) < 0.0;
  AppendPolygons(prim, idx, base_it->second, flip, *material);
  HRAD_RETURN_IF_ERROR(ReadStatus());
  if (polygons_.size() > options_.max_polygons)
    return Fail("more than " + std::to_string(options_.max_polygons) + " polygons (LoadOptions::max_polygons)");
  ReportProgress(options_.progress, ++primitives_done_);
  return Status::Ok();
}

Status Extractor::AddMesh(int mesh_index, const glm::dmat4& world) {
  if (mesh_index < 0 || static_cast<size_t>(mesh_index) >= model_.meshes.size())
    return Fail("mesh " + std::to_string(mesh_index) + " does not exist (there are " +
                std::to_string(model_.meshes.size()) + ")");
  std::map<int, uint32_t> vertex_base;
  const auto& prims = model_.meshes[static_cast<size_t>(mesh_index)].primitives;
  for (size_t p = 0; p < prims.size(); ++p)
    HRAD_RETURN_IF_ERROR(AddPrimitive(mesh_index, static_cast<int>(p), world, vertex_base));
  return Status::Ok();
}

// A perspective camera looks down its node's local -Z, up +Y.
Status Extractor::AddCamera(int node_index, const glm::dmat4& world) {
  const int ci = model_.nodes[static_cast<size_t>(node_index)].camera;
  if (static_cast<size_t>(ci) >= model_.cameras.size())
    return Fail("node " + std::to_string(node_index) + ": camera " + std::to_string(ci) + " does not exist");
  const tinygltf::Camera& gc = model_.cameras[static_cast<size_t>(ci)];
  if (gc.type != "perspective") {
    report_.warnings.push_back(path_ + ": camera " + std::to_string(ci) + " is not perspective, skipped");
    return Status::Ok();
  }
  Camera c;
  c.name = !gc.name.empty() ? gc.name : model_.nodes[static_cast<size_t>(node_index)].name;
  const glm::dvec3 eye(world[3]);
  const glm::dvec3 forward = glm::normalize(-glm::dvec3(world[2]));
  c.eye = glm::vec3(eye);
  c.target = glm::vec3(eye + forward);
  c.up = glm::vec3(glm::normalize(glm::dvec3(world[1])));
  c.yfov = static_cast<float>(gc.perspective.yfov);
  if (gc.perspective.aspectRatio > 0.0) c.aspect = static_cast<float>(gc.perspective.aspectRatio);
  scene_.cameras.push_back(c);  // ValidateScene rejects a non-finite one
  return Status::Ok();
}

Expected<glm::dmat4> Extractor::LocalTransform(int node_index) const {
  const tinygltf::Node& n = model_.nodes[static_cast<size_t>(node_index)];
  const std::string where = "node " + std::to_string(node_index);
  auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  if (!n.matrix.empty()) {
    if (n.matrix.size() != 16) return Fail(where + ": matrix has " + std::to_string(n.matrix.size()) + " numbers, not 16");
    if (!finite(n.matrix)) return Fail(where + ": non-finite matrix");
    glm::dmat4 m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = n.matrix[static_cast<size_t>(c * 4 + r)];
    return m;
  }
  if ((!n.translation.empty() && n.translation.size() != 3) || (!n.rotation.empty() && n.rotation.size() != 4) ||
      (!n.scale.empty() && n.scale.size() != 3))
    return Fail(where + ": translation, rotation or scale has the wrong number of components");
  if (!finite(n.translation) || !finite(n.rotation) || !finite(n.scale))
    return Fail(where + ": non-finite translation, rotation or scale");
  glm::dmat4 t(1.0), r(1.0), s(1.0);
  if (!n.translation.empty()) t[3] = glm::dvec4(n.translation[0], n.translation[1], n.translation[2], 1.0);
  if (!n.rotation.empty()) {
    // glTF stores quaternions as (x, y, z, w).
    glm::dquat q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
    if (!(glm::length(q) > 0.0)) return Fail(where + ": rotation quaternion is zero");
    r = glm::dmat4(glm::mat3_cast(glm::normalize(q)));
  }
  if (!n.scale.empty()) s = glm::dmat4(glm::dmat3(glm::dvec3(n.scale[0], 0, 0), glm::dvec3(0, n.scale[1], 0), glm::dvec3(0, 0, n.scale[2])));
  return t * r * s;
}

bool FiniteMatrix(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

// Scene roots: the default scene, else scene 0, else every node that is no
// node's child.
Expected<std::vector<int>> Extractor::RootNodes() const {
  if (!model_.scenes.empty()) {
    int s = model_.defaultScene >= 0 ? model_.defaultScene : 0;
    if (static_cast<size_t>(s) >= model_.scenes.size())
      return Fail("default scene " + std::to_string(s) + " does not exist");
    return model_.scenes[static_cast<size_t>(s)].nodes;
  }
  std::vector<bool> is_child(model_.nodes.size(), false);
  for (const auto& n : model_.nodes)
    for (int c : n.children)
      if (c >= 0 && static_cast<size_t>(c) < is_child.size()) is_child[static_cast<size_t>(c)] = true;
  std::vector<int> roots;
  for (size_t i = 0; i < model_.nodes.size(); ++i)
    if (!is_child[i]) roots.push_back(static_cast<int>(i));
  return roots;
}

// Depth-first over the node tree with an explicit stack (a deep chain cannot
// overflow the call stack); a node reached twice means a cycle or a shared
// child, which glTF forbids.
Status Extractor::VisitNodes(const std::vector<int>& roots) {
  std::vector<bool> seen(model_.nodes.size(), false);
  std::vector<std::pair<int, glm::dmat4>> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
  while (!stack.empty()) {
    auto [index, parent] = stack.back();
    stack.pop_back();
    if (index < 0 || static_cast<size_t>(index) >= model_.nodes.size())
      return Fail("node " + std::to_string(index) + " does not exist (there are " +
                  std::to_string(model_.nodes.size()) + ")");
    if (seen[static_cast<size_t>(index)])
      return Fail("node " + std::to_string(index) + " is reached twice (a cycle or a shared child in the node tree)");
    seen[static_cast<size_t>(index)] = true;
    auto local = LocalTransform(index);
    if (!local.ok()) return local.status();
    const glm::dmat4 world = parent * *local;
    if (!FiniteMatrix(world))
      return Fail("node " + std::to_string(index) + ": non-finite world matrix (its transform times its parents')");
    const tinygltf::Node& n = model_.nodes[static_cast<size_t>(index)];
    if (n.mesh >= 0) HRAD_RETURN_IF_ERROR(AddMesh(n.mesh, world));
    if (n.camera >= 0) HRAD_RETURN_IF_ERROR(AddCamera(index, world));
    for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.emplace_back(*c, world);
  }
  return Status::Ok();
}

Status Extractor::CheckReferences() const {
  auto in_range = [](int index, size_t count) { return index >= 0 && static_cast<size_t>(index) < count; };
  const size_t accessors = model_.accessors.size(), views = model_.bufferViews.size();
  for (size_t m = 0; m < model_.meshes.size(); ++m) {
    const auto& prims = model_.meshes[m].primitives;
    for (size_t p = 0; p < prims.size(); ++p) {
      const std::string where = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      for (const auto& [name, index] : prims[p].attributes)
        if (!in_range(index, accessors))
          return Fail(where + ": attribute " + name + ": accessor " + std::to_string(index) +
                      " does not exist (there are " + std::to_string(accessors) + ")");
      if (prims[p].indices != -1 && !in_range(prims[p].indices, accessors))
        return Fail(where + ": indices: accessor " + std::to_string(prims[p].indices) + " does not exist (there are " +
                    std::to_string(accessors) + ")");
      if (prims[p].material != -1 && !in_range(prims[p].material, model_.materials.size()))
        return Fail(where + ": material " + std::to_string(prims[p].material) + " does not exist (there are " +
                    std::to_string(model_.materials.size()) + ")");
    }
  }
  for (size_t a = 0; a < accessors; ++a) {
    const tinygltf::Accessor& accessor = model_.accessors[a];
    const int view = accessor.bufferView;
    if (view != -1 && !in_range(view, views))
      return Fail("accessor " + std::to_string(a) + ": buffer view " + std::to_string(view) +
                  " does not exist (there are " + std::to_string(views) + ")");
  }
  for (size_t v = 0; v < views; ++v)
    if (!in_range(model_.bufferViews[v].buffer, model_.buffers.size()))
      return Fail("buffer view " + std::to_string(v) + ": buffer " + std::to_string(model_.bufferViews[v].buffer) +
                  " does not exist (there are " + std::to_string(model_.buffers.size()) + ")");
  return Status::Ok();
}

Status Extractor::CheckAccessorRanges() const {
  for (size_t a = 0; a < model_.accessors.size(); ++a) {
    const tinygltf::Accessor& accessor = model_.accessors[a];
    if (accessor.bufferView == -1 || accessor.sparse.isSparse) continue;
    const int component = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(accessor.componentType));
    const int components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(accessor.type));
    const std::string what = "accessor " + std::to_string(a);
    if (component <= 0 || components <= 0)
      return Fail(what + ": unknown component type " + std::to_string(accessor.componentType) + " or type " +
                  std::to_string(accessor.type));
    Expected<AccessorView> located = Locate(accessor, static_cast<size_t>(component * components), what);
    if (!located.ok()) return located.status();
  }
  return Status::Ok();
}

Expected<Scene> Extractor::Run() {
  HRAD_RETURN_IF_ERROR(CheckReferences());
  auto roots = RootNodes();
  if (!roots.ok()) return roots.status();
  HRAD_RETURN_IF_ERROR(VisitNodes(*roots));
  // Every accessor's bytes inside its view and buffer, used or not: the
  // used ones were checked as they were read, with their role in the error.
  HRAD_RETURN_IF_ERROR(CheckAccessorRanges());
  // Into exactly sized arrays, block by block: the peak is the Scene plus a block.
  positions_.MoveTo(scene_.positions);
  polygons_.MoveTo(scene_.polygons);
  polygon_material_.MoveTo(scene_.polygon_material);
  if (options_.vertex_radiosity) radiosity_.MoveTo(*options_.vertex_radiosity);
  if (skipped_primitives_ > 0)
    report_.warnings.push_back(path_ + ": skipped " + std::to_string(skipped_primitives_) +
                               " primitive(s) of mode POINTS or LINES (not surfaces)");
  ValidationReport validation;
  // A lit scene is a result, judged (hrad compare) and shown as written:
  // cutting it would make vertices that carry no radiosity.
  const bool lit = options_.vertex_radiosity && !options_.vertex_radiosity->empty();
  HRAD_RETURN_IF_ERROR(ValidateScene(scene_, path_, &validation, lit ? CuttingRepairs::kOff : options_.cutting_repairs));
  if (lit && options_.vertex_radiosity->size() != scene_.positions.size())
    return Status::Internal(path_ + ": validation changed the vertices of a lit scene");
  report_.warnings.insert(report_.warnings.end(), validation.warnings.begin(), validation.warnings.end());
  // Exact already, unless ValidateScene dropped or split polygons.
  scene_.positions.shrink_to_fit();
  scene_.polygons.shrink_to_fit();
  scene_.polygon_material.shrink_to_fit();
  return std::move(scene_);
}

}  // namespace

Expected<Scene> LoadScene(const std::string& path, const LoadOptions& options, LoadReport* report) {
  LoadReport local;
  LoadReport& rep = report ? *report : local;
  if (options.vertex_radiosity) options.vertex_radiosity->clear();
  if (HasExtension(path, ".mgf") && options.vertex_radiosity && !options.vertex_radiosity_optional)
    return Status::InvalidInput(path + ": an MGF scene carries no radiosity (expected a lit .glb or .gltf)");
  if (HasExtension(path, ".mgf")) {
    auto scene = ReadMgf(path, options, rep);
    if (!scene.ok()) return scene.status();
    ValidationReport validation;
    HRAD_RETURN_IF_ERROR(ValidateScene(*scene, path, &validation, options.cutting_repairs));
    rep.warnings.insert(rep.warnings.end(), validation.warnings.begin(), validation.warnings.end());
    scene->positions.shrink_to_fit();
    scene->polygons.shrink_to_fit();
    scene->polygon_material.shrink_to_fit();
    return scene;
  }
  if (!HasExtension(path, ".glb") && !HasExtension(path, ".gltf"))
    return Status::InvalidInput(path + ": unknown extension (expected .glb, .gltf or .mgf)");
  auto parsed = ParseWithTinyGltf(path, options, rep);
  if (!parsed.ok()) return parsed.status();
#ifdef __GLIBC__
  // The JSON documents parsed above are freed, but glibc keeps their pages
  // in its heap, resident, while the geometry is built in mapped blocks.
  malloc_trim(0);
#endif
  return Extractor(path, *parsed, options, rep).Run();
}

}  // namespace hrad
