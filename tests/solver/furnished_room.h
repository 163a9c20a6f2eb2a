// One room of the MH hall (tables, chairs, shelves, lamps), for tests of
// what clusters of furniture send and receive.
#pragma once

#include <gtest/gtest.h>

#include "hrad/scene.h"
#include "scene/procedural.h"
#include "scene/scene_sink.h"

namespace hrad {

// The room, validated; an empty scene (and a test failure) if it is not.
inline Scene FurnishedRoom() {
  HallParams params;
  params.preset = HallPreset::kMH;
  params.rooms_x = params.rooms_z = 1;
  SceneCollector collector;
  EXPECT_TRUE(GenerateHall(params, collector).ok());
  Scene scene = collector.Take();
  EXPECT_TRUE(ValidateScene(scene, "furnished room").ok());
  return scene;
}

}  // namespace hrad
