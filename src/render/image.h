// A linear RGB float image and its writers.
#pragma once

#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "hrad/status.h"

namespace hrad {

struct Image {
  int width = 0, height = 0;
  std::vector<glm::vec3> pixels;  // row-major, top row first, linear RGB

  Image() = default;
  Image(int w, int h) : width(w), height(h), pixels(static_cast<size_t>(w) * static_cast<size_t>(h), glm::vec3(0.f)) {}
  glm::vec3& at(int x, int y) { return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)]; }
  const glm::vec3& at(int x, int y) const {
    return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)];
  }
};

// Writes by extension: .png (8-bit sRGB after tone mapping: value * exposure,
// clamped to [0, 1], sRGB transfer curve) or .pfm (linear float, exact).
// Written to a temporary file and renamed, so an existing file is never left
// half-written. Errors name the path.
Status WriteImage(const Image& image, const std::string& path, float exposure = 1.f);

// Reads a .pfm written by WriteImage (or any colour PFM, either byte order).
Expected<Image> ReadPfm(const std::string& path);

}  // namespace hrad
