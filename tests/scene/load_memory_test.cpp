// The loaded scene holds its geometry in exactly sized arrays, so that
// GeometryBytes (the figure `hrad info` and the solver's meminit report) is
// the memory the input needs, not the doubling slack of the reader.
#include <gtest/gtest.h>

#include "gltf_fixture.h"
#include "hrad/scene_io.h"
#include "scene/procedural.h"
#include "scene/scene_sink.h"

namespace hrad {
namespace {

class LoadMemoryTest : public gltf_test::GltfTest {};

TEST_F(LoadMemoryTest, LoadedArraysCarryNoSlack) {
  ASSERT_NO_FATAL_FAILURE(WriteTwoRoomHall("h.glb"));
  Expected<Scene> scene = LoadScene(Path("h.glb"));
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  const size_t exact = scene->positions.size() * sizeof(glm::vec3) + scene->polygons.size() * sizeof(PolygonIndices) +
                       scene->polygon_material.size() * sizeof(uint32_t);
  EXPECT_GT(scene->polygon_count(), 1000u);
  EXPECT_EQ(scene->GeometryBytes(), exact);
}

}  // namespace
}  // namespace hrad
