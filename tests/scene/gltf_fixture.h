// Shared by the glTF tests: a per-test temporary directory, file helpers, a
// small test scene, and a minimal hand-made glTF model (one unit square as two
// triangles) that the malformed-input cases edit one field at a time.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hrad/scene.h"
#include "hrad/scene_io.h"
#include "scene/procedural.h"
#include "scene/scene_sink.h"

namespace hrad::gltf_test {

using Bytes = std::vector<unsigned char>;
using nlohmann::json;

class GltfTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("hrad_gltf_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::permissions(dir_, std::filesystem::perms::owner_all, ec);
    std::filesystem::remove_all(dir_, ec);
  }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  void Write(const std::string& name, const Bytes& bytes) const {
    std::ofstream out(Path(name), std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  void Write(const std::string& name, const std::string& text) const { Write(name, Bytes(text.begin(), text.end())); }
  Bytes Read(const std::string& name) const {
    std::ifstream in(Path(name), std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  // Writes a hall of two furnished rooms (a few thousand polygons, several
  // 1,024-polygon chunks and GLB window refills) as `name`.
  void WriteTwoRoomHall(const std::string& name) const {
    SceneCollector collector;
    HallParams params;
    params.rooms_x = 2;
    params.rooms_z = 1;
    ASSERT_TRUE(GenerateHall(params, collector).ok());
    ASSERT_TRUE(SaveScene(collector.scene(), Path(name)).ok());
  }

  // Writes NAME.gltf with `j` and, if `bin` is not empty, NAME.bin (which
  // buffers[0].uri should name). Returns the .gltf path.
  std::string WriteGltf(const std::string& name, const json& j, const Bytes& bin) const {
    if (!bin.empty()) Write(name + ".bin", bin);
    Write(name + ".gltf", j.dump(1));
    return Path(name + ".gltf");
  }

  // Loads `path` expecting failure: the message names the file and contains
  // `phrase`.
  // Success when LoadScene(path) fails with a message that starts with the
  // path and contains `phrase`. Use as EXPECT_TRUE(LoadFailsWith(...)).
  ::testing::AssertionResult LoadFailsWith(const std::string& path, const std::string& phrase) const {
    auto scene = LoadScene(path);
    if (scene.ok()) return ::testing::AssertionFailure() << path << " loaded, expected: " << phrase;
    const std::string& msg = scene.status().message();
    if (msg.rfind(path, 0) != 0) return ::testing::AssertionFailure() << "message does not start with the path: " << msg;
    if (msg.find(phrase) == std::string::npos)
      return ::testing::AssertionFailure() << "expected '" << phrase << "' in: " << msg;
    return ::testing::AssertionSuccess();
  }

  std::filesystem::path dir_;
};

// Appends a value's bytes (little-endian host) to a buffer.
template <typename T>
void Append(Bytes& b, const T& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  b.insert(b.end(), p, p + sizeof v);
}

// A unit square in z = 0, facing +z, as two triangles (0 1 2), (0 2 3):
// POSITION accessor 0 (4 x VEC3 in view 0, bytes 0..48) and indices accessor 1
// (6 x UNSIGNED_INT in view 1, bytes 48..72) in buffer 0 = NAME.bin.
struct MiniModel {
  json j;
  Bytes bin;
};

inline MiniModel MakeMiniModel(const std::string& name) {
  MiniModel m;
  const float pos[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : pos)
    for (float c : p) Append(m.bin, c);
  for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) Append(m.bin, i);
  m.j = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", json::array({{{"nodes", {0}}}})},
      {"nodes", json::array({{{"mesh", 0}}})},
      {"meshes", json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}}},
                                                             {"indices", 1},
                                                             {"material", 0}}})}}})},
      {"materials", json::array({{{"name", "grey"},
                                  {"pbrMetallicRoughness", {{"baseColorFactor", {0.5, 0.5, 0.5, 1.0}}}}}})},
      {"accessors", json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
                                 {{"bufferView", 1}, {"componentType", 5125}, {"count", 6}, {"type", "SCALAR"}}})},
      {"bufferViews", json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
                                   {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 24}}})},
      {"buffers", json::array({{{"byteLength", 72}, {"uri", name + ".bin"}}})}};
  return m;
}

// A .glb of `j` (its JSON chunk padded with spaces) and, if `bin` is not
// empty, a BIN chunk of `bin` padded with zeros to a multiple of 4.
inline Bytes MakeGlb(const json& j, Bytes bin) {
  std::string text = j.dump();
  text.resize((text.size() + 3) / 4 * 4, ' ');
  bin.resize((bin.size() + 3) / 4 * 4, 0);
  Bytes b;
  Append(b, uint32_t{0x46546C67});
  Append(b, uint32_t{2});
  Append(b, static_cast<uint32_t>(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  Append(b, static_cast<uint32_t>(text.size()));
  Append(b, uint32_t{0x4E4F534A});
  b.insert(b.end(), text.begin(), text.end());
  if (!bin.empty()) {
    Append(b, static_cast<uint32_t>(bin.size()));
    Append(b, uint32_t{0x004E4942});
    b.insert(b.end(), bin.begin(), bin.end());
  }
  return b;
}

// The MiniModel as a .glb: buffer 0 is the BIN chunk (no uri).
inline Bytes MiniGlb(MiniModel m) {
  m.j["buffers"][0].erase("uri");
  return MakeGlb(m.j, m.bin);
}

// Overwrites the 4 bytes at `offset` with `v`.
inline void Poke(Bytes& b, size_t offset, uint32_t v) { std::memcpy(&b[offset], &v, 4); }
inline void PokeFloat(Bytes& b, size_t offset, float v) { std::memcpy(&b[offset], &v, 4); }

}  // namespace hrad::gltf_test
