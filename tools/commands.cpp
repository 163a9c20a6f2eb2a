#include "commands.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "hrad/scene.h"
#include "hrad/scene_io.h"
#include "scene/spatial_order.h"
#include "util/progress.h"

namespace hrad::cli {

namespace {
CommandList& Registry() {
  static CommandList list;
  return list;
}
}  // namespace

bool GlobalOptions::ProgressEnabled() const { return !quiet && Progress::StderrIsTerminal(); }

void RegisterCommands(CLI::App& app, const GlobalOptions& global) {
  AddBatchCommand(app, global, Registry());
  AddCompareCommand(app, global, Registry());
  AddConvertCommand(app, global, Registry());
  AddGenerateCommand(app, global, Registry());
  AddInfoCommand(app, global, Registry());
  AddReferenceCommand(app, global, Registry());
  AddRenderCommand(app, global, Registry());
  AddSolveCommand(app, global, Registry());
}

int RunSelected(const CLI::App& /*app*/) {
  for (const Command& c : Registry())
    if (c.app->parsed()) return c.run();
  return kExitUsage;
}

int ReportError(const Status& status) {
  std::fprintf(stderr, "hrad: error: %s\n", status.message().c_str());
  return status.code() == StatusCode::kInternal ? kExitInternal : kExitUsage;
}

CLI::Validator FiniteIn(double min, double max, const std::string& what) {
  return CLI::Validator(
      [min, max, what](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < min || v > max)
          return "must be " + what + ", not " + text;
        return std::string();
      },
      what);
}

void Warn(const std::string& message) { std::fprintf(stderr, "hrad: warning: %s\n", message.c_str()); }

Expected<Scene> LoadSceneForCommand(const std::string& path, const GlobalOptions& global,
                                    std::vector<glm::vec3>* radiosity) {
  Progress progress("loading " + path, 0, global.ProgressEnabled());
  LoadOptions options;
  options.progress = &progress;
  options.merge_quads = !global.no_merge_quads;
  options.mgf_segments = global.mgf_segments;
  options.clip_reflectance = global.clip_reflectance;
  options.mgf_one_sided = global.mgf_one_sided;
  if (radiosity) {
    options.vertex_radiosity = radiosity;
    options.vertex_radiosity_optional = true;
    options.merge_quads = false;  // the triangles the radiosity was written on
  }
  LoadReport report;
  Expected<Scene> scene = LoadScene(path, options, &report);
  progress.Finish();
  for (const std::string& w : report.warnings) Warn(w);
  return scene;
}

Expected<Scene> LoadSceneWithPolygons(const std::string& path, const GlobalOptions& global,
                                      std::vector<glm::vec3>* radiosity) {
  Expected<Scene> scene = LoadSceneForCommand(path, global, radiosity);
  if (scene.ok() && scene->polygon_count() == 0)
    return Status::InvalidInput(path + ": the scene has no polygons (no mesh that a node of the scene uses holds any)");
  // Ids in spatial order, so that texture chunks hold neighbours whatever
  // order the file gave (scene/spatial_order.h); the same order for solve,
  // reference and render of one file.
  if (scene.ok()) OrderPolygonsSpatially(*scene);
  return scene;
}

}  // namespace hrad::cli
