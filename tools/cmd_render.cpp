// hrad render: a ray-cast view of a scene: a lit scene's interpolated
// radiosity, or reflectance and emission until a solution exists.
#include <memory>
#include <optional>

#include "commands.h"
#include "render/lit_shader.h"
#include "render/raycast.h"
#include "util/progress.h"
#include "visibility/visibility.h"

namespace hrad::cli {

namespace {

struct RenderArgs {
  std::string scene;
  std::string output;
  std::optional<std::string> camera;
  RenderOptions options;
  float exposure = 1.f;
};

int RunRender(const RenderArgs& args, const GlobalOptions& global) {
  // A lit scene (hrad solve -o) is shown by its radiosity, interpolated
  // across each polygon; any other by its reflectance and emission. Its
  // triangles are read as written, for the interpolation.
  std::vector<glm::vec3> radiosity;
  Expected<Scene> scene = LoadSceneWithPolygons(args.scene, global, &radiosity);
  if (!scene.ok()) return ReportError(scene.status());
  Expected<Camera> camera = ChooseCamera(*scene, args.scene, args.camera);
  if (!camera.ok()) return ReportError(camera.status());

  Progress build_progress("building BVH", 100, global.ProgressEnabled());
  VisibilityOptions vis_options;
  vis_options.progress = &build_progress;
  auto visibility = Visibility::Build(*scene, vis_options);
  build_progress.Finish();
  if (!visibility.ok()) return ReportError(visibility.status());

  const Shader shader =
      radiosity.empty() ? PreviewShader(*scene) : LitShader(*scene, radiosity, camera->eye);
  Image image = RenderView(**visibility, *camera, args.options, shader);
  if (Status st = WriteImage(image, args.output, args.exposure); !st.ok()) return ReportError(st);
  return kExitOk;
}

}  // namespace

void AddRenderCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "ray-cast a view of a scene to .png or .pfm");
  sub->add_option("scene", args->scene,
                  "scene file (.glb, .gltf or .mgf); a lit scene (hrad solve -o) is shown by its radiosity, any "
                  "other by its reflectance and emission")
      ->required();
  sub->add_option("-o,--output", args->output, "image file (.png tone-mapped sRGB, .pfm linear)")->required();
  sub->add_option("--camera", args->camera,
                  "eye_x,eye_y,eye_z,target_x,target_y,target_z,up_x,up_y,up_z,fov_degrees "
                  "(default: the scene's first camera)");
  sub->add_option("--width", args->options.width, "image width in pixels")->capture_default_str()->check(
      CLI::Range(1, 16384));
  sub->add_option("--height", args->options.height, "image height in pixels")->capture_default_str()->check(
      CLI::Range(1, 16384));
  sub->add_option("--spp", args->options.samples_per_pixel, "samples per pixel (rounded to a square)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  sub->add_option("--exposure", args->exposure, "scale applied before tone mapping (PNG only)")
      ->capture_default_str()
      ->check(FinitePositive());
  commands.push_back({sub, [args, &global] { return RunRender(*args, global); }});
}

}  // namespace hrad::cli
