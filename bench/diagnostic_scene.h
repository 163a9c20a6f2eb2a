// A diagnostic tool's scene: loaded from its file with its visibility
// structure built, or a message on stderr (the tool then exits 1).
#pragma once

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "hrad/scene_io.h"
#include "visibility/visibility.h"

namespace hrad {

struct DiagnosticScene {
  Scene scene;
  std::unique_ptr<Visibility> visibility;
};

inline std::optional<DiagnosticScene> LoadDiagnosticScene(const std::string& path) {
  auto scene = LoadScene(path);
  if (!scene.ok()) {
    std::fprintf(stderr, "%s\n", scene.status().message().c_str());
    return std::nullopt;
  }
  DiagnosticScene out{std::move(*scene), nullptr};
  auto visibility = Visibility::Build(out.scene);
  if (!visibility.ok()) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), visibility.status().message().c_str());
    return std::nullopt;
  }
  out.visibility = std::move(*visibility);
  return out;
}

}  // namespace hrad
