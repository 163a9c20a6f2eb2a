// hrad reference: the independent Monte Carlo reference at a fixed set of
// stratified, area-proportional points (src/reference/), written as JSON
// with the points, so that any solution can be compared with it later.
#include <chrono>
#include <cstdio>
#include <memory>

#include <cmath>
#include <cstring>
#include <optional>

#include <glm/common.hpp>

#include "commands.h"
#include "render/image.h"
#include "render/raycast.h"
#include "util/path.h"
#include "reference/error_measures.h"
#include "reference/path_tracer.h"
#include "reference/reference_file.h"
#include "reference/reference_points.h"
#include "visibility/visibility.h"

namespace hrad::cli {

namespace {

struct ReferenceArgs {
  std::string scene, output;
  size_t points = 4096;
  ReferenceOptions options;
  // The image: mean radiance and, beside it, the variance of that mean.
  std::optional<std::string> image, camera;
  RenderOptions render{128, 128, 16, 1};
  int renders = 4;
};

// The camera view by path tracing: `renders` independent images (each
// pixel the mean of render.samples_per_pixel one-path estimates of B / pi at
// its stratified hits), their mean, and the variance of that mean per pixel
// and channel from their spread.
Status ReferenceImage(const Scene& scene, const Visibility& visibility, const ReferenceArgs& args) {
  auto camera = ChooseCamera(scene, args.scene, args.camera);
  if (!camera.ok()) return camera.status();
  const ReferenceTracer tracer(scene, visibility);
  std::vector<Image> renders;
  for (int k = 0; k < args.renders; ++k) {
    ReferenceOptions one = args.options;
    one.paths_per_point = 1;
    one.seed = args.options.seed + 1000003ull * static_cast<uint64_t>(k + 1);
    RenderOptions ro = args.render;
    ro.seed = args.render.seed + static_cast<uint64_t>(k);
    renders.push_back(RenderView(visibility, *camera, ro, [&](const Hit& hit, glm::vec3 dir) {
      const glm::vec3 x = camera->eye + hit.t * dir;
      uint32_t bits[3];
      std::memcpy(bits, &x, sizeof bits);
      const uint64_t index = (static_cast<uint64_t>(bits[0]) << 32 | bits[1]) ^ (static_cast<uint64_t>(bits[2]) << 16);
      return tracer.Estimate(hit.polygon, x, index, one).mean / static_cast<float>(M_PI);
    }));
  }
  Image mean(args.render.width, args.render.height), variance(args.render.width, args.render.height);
  const float n = static_cast<float>(args.renders);
  for (size_t i = 0; i < mean.pixels.size(); ++i) {
    glm::vec3 sum(0.f), sq(0.f);
    for (const Image& r : renders) sum += r.pixels[i], sq += r.pixels[i] * r.pixels[i];
    mean.pixels[i] = sum / n;
    variance.pixels[i] = glm::max(glm::vec3(0.f), (sq - sum * sum / n) / (n - 1.f)) / n;
  }
  HRAD_RETURN_IF_ERROR(WriteImage(mean, *args.image, 1.f));
  return WriteImage(variance, ReferenceVariancePath(*args.image), 1.f);
}

int RunReference(ReferenceArgs args, const GlobalOptions& global) {
  Expected<Scene> scene = LoadSceneWithPolygons(args.scene, global);
  if (!scene.ok()) return ReportError(scene.status());
  VisibilityOptions by_side;
  by_side.hits_by_side = true;  // two-sided surfaces: paths go on from the twin facing them (ReferenceTracer)
  auto visibility = Visibility::Build(*scene, by_side);
  if (!visibility.ok()) return ReportError(visibility.status());
  const auto start = std::chrono::steady_clock::now();
  ReferenceSet r;
  r.scene = args.scene;
  r.options = args.options;
  r.samples = StratifiedReferencePoints(*scene, args.points, args.options.seed);
  std::vector<ReferencePoint> at;
  for (const ReferenceSample& s : r.samples) at.push_back(s.at);
  r.estimates = ReferenceTracer(*scene, **visibility).EstimateBatch(at, args.options);
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Status saved = SaveReference(r, args.output);
  if (!saved.ok()) return ReportError(saved);
  if (args.image) {
    const Status image = ReferenceImage(*scene, **visibility, args);
    if (!image.ok()) return ReportError(image);
  }
  // Area-weighted relative noise (luminance) over the points that hrad
  // compare will use (lit, relative standard error at most 25%).
  double area = 0.0, noise = 0.0;
  size_t unresolved = 0;
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const double y = Luminance(glm::dvec3(r.estimates[i].mean));
    const double sy = Luminance(glm::dvec3(r.estimates[i].standard_error));
    if (!(y > 0.0)) continue;
    if (sy > 0.25 * y) {
      ++unresolved;
      continue;
    }
    area += static_cast<double>(r.samples[i].area);
    noise += static_cast<double>(r.samples[i].area) * (sy / y) * (sy / y);
  }
  if (!global.quiet)
    std::printf("%s: %zu points, %d paths each, %.1f s; relative noise (RMS of standard error / B) %.4f, "
                "%zu points unresolved (over 25%%); wrote %s\n",
                args.scene.c_str(), r.samples.size(), args.options.paths_per_point, r.time_s,
                area > 0.0 ? std::sqrt(noise / area) : 0.0, unresolved, args.output.c_str());
  return kExitOk;
}

}  // namespace

void AddReferenceCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands) {
  auto args = std::make_shared<ReferenceArgs>();
  args->options.paths_per_point = 1024;
  CLI::App* sub = app.add_subcommand("reference", "Monte Carlo reference radiosity at stratified points (JSON)");
  sub->add_option("scene", args->scene, "scene file (.glb, .gltf or .mgf)")->required();
  sub->add_option("-o,--output", args->output, "reference file (.json)")->required();
  sub->add_option("--points", args->points, "about this many points, area-proportional, at least one per polygon")
      ->capture_default_str()
      ->check(CLI::Range(size_t{1}, size_t{100000000}));
  sub->add_option("--paths", args->options.paths_per_point, "paths per point")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000000));
  sub->add_option("--seed", args->options.seed, "seed of points and paths")->capture_default_str();
  sub->add_option("--max-bounces", args->options.max_bounces, "bounce cap")->capture_default_str()->check(CLI::Range(1, 100000));
  sub->add_option("--image", args->image, "also the camera view: linear radiance (.pfm) and its variance (.var.pfm)")
      ->check([](const std::string& p) { return HasExtension(p, ".pfm") ? std::string() : std::string("must end in .pfm"); });
  sub->add_option("--camera", args->camera, "camera for --image (see hrad render --help)");
  sub->add_option("--width", args->render.width, "image width")->capture_default_str()->check(CLI::Range(1, 16384));
  sub->add_option("--height", args->render.height, "image height")->capture_default_str()->check(CLI::Range(1, 16384));
  sub->add_option("--image-spp", args->render.samples_per_pixel, "paths per pixel and render")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  sub->add_option("--image-renders", args->renders, "independent renders (their spread gives the variance)")
      ->capture_default_str()
      ->check(CLI::Range(2, 1024));
  commands.push_back({sub, [args, &global] { return RunReference(*args, global); }});
}

}  // namespace hrad::cli
