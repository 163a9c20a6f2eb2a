// SceneSink: where generators and readers deliver a scene piece by piece.
//
// Large procedural scenes (a 20 M-polygon hall) never exist whole in memory:
// the generator hands one chunk (a room, a glTF node) at a time to a sink,
// which either collects them into one Scene (SceneCollector) or streams them
// to disk (the glTF stream writer). A chunk is self-contained: its polygons
// index its own positions and its own materials.
#pragma once

#include <string>

#include "hrad/scene.h"

namespace hrad {

class SceneSink {
 public:
  virtual ~SceneSink() = default;
  // Takes one chunk; `name` names it in the output (a glTF node name).
  virtual Status AddChunk(const std::string& name, const Scene& chunk) = 0;
  // Cameras of the whole scene (may be called at any time).
  virtual Status AddCamera(const Camera& camera) = 0;
};

// Collects chunks into one Scene, merging materials that are equal.
class SceneCollector final : public SceneSink {
 public:
  Status AddChunk(const std::string& name, const Scene& chunk) override;
  Status AddCamera(const Camera& camera) override {
    scene_.cameras.push_back(camera);
    return Status::Ok();
  }
  Scene& scene() { return scene_; }
  Scene Take() { return std::move(scene_); }

 private:
  Scene scene_;
};

}  // namespace hrad
