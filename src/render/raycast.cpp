#include "render/raycast.h"

#include <cmath>
#include <sstream>
#include <vector>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "util/parallel.h"
#include "util/random.h"

namespace hrad {

Image RenderView(const Visibility& visibility, const Camera& camera, const RenderOptions& options,
                 const Shader& shader) {
  Image image(options.width, options.height);
  // Camera frame: forward f, right r, true up u; the image plane at distance 1.
  const glm::vec3 f = glm::normalize(camera.target - camera.eye);
  const glm::vec3 r = glm::normalize(glm::cross(f, camera.up));
  const glm::vec3 u = glm::cross(r, f);
  const float half_h = std::tan(0.5f * camera.yfov);
  const float half_w = half_h * static_cast<float>(options.width) / static_cast<float>(options.height);
  const int spp_side = std::max(1, static_cast<int>(std::lround(std::sqrt(options.samples_per_pixel))));
  const int spp = spp_side * spp_side;

  // One batch per image row keeps memory small and threads busy.
  std::vector<Ray> rays(static_cast<size_t>(options.width) * static_cast<size_t>(spp));
  std::vector<Hit> hits(rays.size());
  for (int y = 0; y < options.height; ++y) {
    Rng rng(options.seed, static_cast<uint64_t>(y));
    for (int x = 0; x < options.width; ++x)
      for (int s = 0; s < spp; ++s) {
        float sx = (static_cast<float>(s % spp_side) + rng.Uniform()) / static_cast<float>(spp_side);
        float sy = (static_cast<float>(s / spp_side) + rng.Uniform()) / static_cast<float>(spp_side);
        float px = (2.f * (static_cast<float>(x) + sx) / static_cast<float>(options.width) - 1.f) * half_w;
        float py = (1.f - 2.f * (static_cast<float>(y) + sy) / static_cast<float>(options.height)) * half_h;
        rays[static_cast<size_t>(x * spp + s)] = Ray{camera.eye, glm::normalize(f + px * r + py * u), INFINITY};
      }
    visibility.Intersect(rays, hits);
    // Shading in parallel too: a reference shader traces paths per sample.
    ThreadPool::Default().ParallelFor(static_cast<size_t>(options.width), 4, [&](size_t begin, size_t end) {
      for (size_t x = begin; x < end; ++x) {
        glm::vec3 sum(0.f);
        for (int s = 0; s < spp; ++s) {
          const size_t i = x * static_cast<size_t>(spp) + static_cast<size_t>(s);
          if (hits[i].hit()) sum += shader(hits[i], rays[i].direction);
        }
        image.at(static_cast<int>(x), y) = sum / static_cast<float>(spp);
      }
    });
  }
  return image;
}

Shader PreviewShader(const Scene& scene) {
  return [&scene](const Hit& hit, glm::vec3 view_dir) {
    const Material& m = scene.MaterialOf(hit.polygon);
    const std::array<glm::vec3, 4> c = scene.Corners(hit.polygon);
    glm::vec3 n = geometry::Normal(std::span<const glm::vec3>(c.data(), scene.IsQuad(hit.polygon) ? 4 : 3));
    float cos_view = -glm::dot(n, view_dir);
    if (cos_view <= 0.f) return glm::vec3(0.f);  // back faces neither emit nor reflect
    if (m.IsEmitter()) return m.emission / static_cast<float>(M_PI);
    return m.reflectance * (0.25f + 0.75f * cos_view);
  };
}

Expected<Camera> ParseCamera(const std::string& text) {
  std::vector<float> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stof(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      return Status::InvalidInput("'" + item + "' is not a number");
    }
  }
  if (v.size() != 10)
    return Status::InvalidInput("expected 10 numbers eye(3),target(3),up(3),fov_degrees, got " +
                                std::to_string(v.size()));
  Camera c;
  c.name = "command line";
  c.eye = {v[0], v[1], v[2]};
  c.target = {v[3], v[4], v[5]};
  c.up = {v[6], v[7], v[8]};
  c.yfov = v[9] * static_cast<float>(M_PI) / 180.f;
  for (float x : v)
    if (!std::isfinite(x)) return Status::InvalidInput("numbers must be finite");
  if (!(v[9] > 0.f && v[9] < 179.f)) return Status::InvalidInput("field of view must be in (0, 179) degrees");
  const glm::vec3 f = c.target - c.eye;
  if (glm::length(f) == 0.f || glm::length(glm::cross(f, c.up)) == 0.f)
    return Status::InvalidInput("eye equals target, or up is parallel to the view direction");
  return c;
}

Expected<Camera> ChooseCamera(const Scene& scene, const std::string& source, const std::optional<std::string>& spec,
                              const std::string& flag) {
  if (spec) {
    Expected<Camera> camera = ParseCamera(*spec);
    if (!camera.ok()) return camera.status().WithPrefix(flag + " '" + *spec + "'");
    return camera;
  }
  if (scene.cameras.empty())
    return Status::InvalidInput(source + ": the scene has no camera; give one with " + flag + " eye,target,up,fov");
  return scene.cameras.front();
}

}  // namespace hrad
