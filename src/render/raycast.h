// A ray-cast view of a scene: one closest hit per sample, shaded by a
// caller-supplied function (reflectance and emission before a solution
// exists, the solved radiosity afterwards).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <glm/vec3.hpp>

#include "hrad/scene.h"
#include "render/image.h"
#include "visibility/visibility.h"

namespace hrad {

// Outgoing radiance (linear RGB, W/m^2/sr) seen along `view_dir` at a hit.
// Called concurrently from several threads.
using Shader = std::function<glm::vec3(const Hit& hit, glm::vec3 view_dir)>;

struct RenderOptions {
  int width = 512;
  int height = 512;
  int samples_per_pixel = 4;  // stratified jittered samples in each pixel
  uint64_t seed = 1;
};

// Renders the view of `camera` with `shader`; pixels hit nothing are black.
// Rays are traced in batches through Visibility::Intersect (multi-threaded).
Image RenderView(const Visibility& visibility, const Camera& camera, const RenderOptions& options,
                 const Shader& shader);

// The shader used before a solution exists: emitters show their radiance
// E / pi, other surfaces their reflectance times a headlight term (cosine
// between the view ray and the surface normal), in the range [0, 1].
Shader PreviewShader(const Scene& scene);

// Parses "ex,ey,ez,tx,ty,tz,ux,uy,uz,fov_degrees" (10 numbers); errors say
// what is wrong, not which option gave the text (callers add that).
Expected<Camera> ParseCamera(const std::string& text);

// The camera to render: `spec` if given (ParseCamera; its errors prefixed
// with `flag` and the text), else the scene's first camera, else an error
// naming `source` and `flag`.
Expected<Camera> ChooseCamera(const Scene& scene, const std::string& source, const std::optional<std::string>& spec,
                              const std::string& flag = "--camera");

}  // namespace hrad
