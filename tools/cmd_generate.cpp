// hrad generate: procedural scenes written as glTF.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "hrad/scene_io.h"
#include "scene/gltf_stream_writer.h"
#include "scene/procedural.h"
#include "util/progress.h"

namespace hrad::cli {

namespace {

struct GenerateArgs {
  std::string output;
  std::string preset = "SH";
  uint64_t seed = 1;
  float reflectance = 0.5f;
  float emission = 1.f;
  std::string hard_case;
  std::string rooms;  // "XxZ", or empty: the preset's grid
};

int SaveSmall(Expected<Scene> scene, const std::string& path) {
  if (!scene.ok()) return ReportError(scene.status());
  ValidationReport report;
  if (Status st = ValidateScene(*scene, "generated scene", &report); !st.ok()) return ReportError(st);
  for (const auto& w : report.warnings) Warn(w);
  if (Status st = SaveScene(*scene, path); !st.ok()) return ReportError(st);
  return kExitOk;
}

int GenerateHallCommand(const GenerateArgs& args, const GlobalOptions& global) {
  Expected<HallPreset> preset = ParseHallPreset(args.preset);
  if (!preset.ok()) return ReportError(preset.status());
  auto writer = GltfStreamWriter::Create(args.output);
  if (!writer.ok()) return ReportError(writer.status());
  Progress progress("generating hall " + args.preset, 0, global.ProgressEnabled());
  HallParams params;
  params.preset = *preset;
  params.seed = args.seed;
  if (!args.rooms.empty()) {
    unsigned x = 0, z = 0;
    char tail = 0;
    if (std::sscanf(args.rooms.c_str(), "%ux%u%c", &x, &z, &tail) != 2 || x < 1 || z < 1 || x > 4096 || z > 4096)
      return ReportError(Status::InvalidInput("--rooms '" + args.rooms + "': expected XxZ, e.g. 2x3 (1 to 4096 each)"));
    params.rooms_x = x;
    params.rooms_z = z;
  }
  if (Status st = GenerateHall(params, **writer, &progress); !st.ok()) return ReportError(st);
  progress.Finish();
  if (Status st = (*writer)->Finish(); !st.ok()) return ReportError(st);
  return kExitOk;
}

}  // namespace

void AddGenerateCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands) {
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* gen = app.add_subcommand("generate", "write a procedural scene as glTF (.glb or .gltf)");
  gen->require_subcommand(1);

  auto add_output = [&](CLI::App* sub) {
    sub->add_option("-o,--output", args->output, "output file (.glb or .gltf)")->required();
  };

  CLI::App* cornell = gen->add_subcommand("cornell", "the published Cornell box (metres)");
  add_output(cornell);
  commands.push_back({cornell, [args] { return SaveSmall(MakeCornellBox(), args->output); }});

  CLI::App* hall = gen->add_subcommand("hall", "a hall of furnished rooms joined by doors");
  add_output(hall);
  hall->add_option("--preset", args->preset, "SH (~65K polygons), MH (~169K), CH (~676K), XL (~5M), XXL (~20M)")
      ->capture_default_str();
  hall->add_option("--seed", args->seed, "random seed: the same seed gives the same bytes")->capture_default_str();
  hall->add_option("--rooms", args->rooms,
                   "a grid of XxZ rooms furnished as the preset's instead of the preset's own (e.g. 1x1: one room)");
  commands.push_back({hall, [args, &global] { return GenerateHallCommand(*args, global); }});

  CLI::App* furnace = gen->add_subcommand("furnace", "closed emitting cube: B = E / (1 - R)");
  add_output(furnace);
  furnace->add_option("--reflectance", args->reflectance, "reflectance R of every face, in [0, 1)")
      ->capture_default_str();
  furnace->add_option("--emission", args->emission, "exitance E of every face, W/m^2")->capture_default_str();
  commands.push_back({furnace, [args] {
                        if (!(args->reflectance >= 0.f && args->reflectance < 1.f))
                          return ReportError(Status::InvalidInput("--reflectance must be in [0, 1)"));
                        if (!(args->emission >= 0.f) || !std::isfinite(args->emission))
                          return ReportError(Status::InvalidInput("--emission must be finite and >= 0"));
                        return SaveSmall(MakeFurnace(args->reflectance, args->emission), args->output);
                      }});

  CLI::App* hard = gen->add_subcommand("hardcase", "small hard cases for tests");
  add_output(hard);
  hard->add_option("name", args->hard_case, "shared-edge, tiny-light, coplanar-overlap, piercing, bright-room or two-sided")->required();
  commands.push_back({hard, [args] {
                        Expected<HardCase> which = ParseHardCase(args->hard_case);
                        if (!which.ok()) return ReportError(which.status());
                        return SaveSmall(MakeHardCase(*which), args->output);
                      }});
}

}  // namespace hrad::cli
