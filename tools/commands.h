// Shared plumbing of the hrad subcommands. Each subcommand lives in its own
// cmd_NAME.cpp and registers itself through one Add*Command function.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <glm/vec3.hpp>

#include "hrad/status.h"

namespace hrad::cli {

constexpr int kExitOk = 0;
constexpr int kExitUsage = 1;     // bad input or usage
constexpr int kExitInternal = 2;  // a bug

struct GlobalOptions {
  bool quiet = false;
  bool no_merge_quads = false;  // LoadOptions::merge_quads off
  uint32_t mgf_segments = 16;   // LoadOptions::mgf_segments
  bool clip_reflectance = false;  // LoadOptions::clip_reflectance
  bool mgf_one_sided = false;     // LoadOptions::mgf_one_sided
  // The command line as given (without the program's name): hrad solve
  // --store records it so that --resume can run it again.
  std::vector<std::string> argv;
  // Progress bars: on unless --quiet or stderr is not a terminal.
  bool ProgressEnabled() const;
};

// A registered subcommand and what runs it once parsed.
struct Command {
  CLI::App* app;
  std::function<int()> run;
};
using CommandList = std::vector<Command>;

void AddBatchCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);
void AddCompareCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);
void AddReferenceCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);
void AddConvertCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);
void AddGenerateCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);
void AddInfoCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);
void AddRenderCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);
void AddSolveCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands);

void RegisterCommands(CLI::App& app, const GlobalOptions& global);
int RunSelected(const CLI::App& app);

// Numeric options' checks: a number in [min, max], NaN and infinity refused
// (CLI11's Range lets NaN through, since every comparison with it is false).
// `what` says what the option is ("a number > 0") in the error message.
CLI::Validator FiniteIn(double min, double max, const std::string& what);
inline CLI::Validator FinitePositive() { return FiniteIn(0x1p-1074, 1.7976931348623157e308, "a number > 0"); }
inline CLI::Validator FiniteNonNegative() { return FiniteIn(0.0, 1.7976931348623157e308, "a number >= 0"); }

// Prints "hrad: error: MESSAGE" and returns the exit code for its kind.
int ReportError(const Status& status);
void Warn(const std::string& message);

}  // namespace hrad::cli

namespace hrad {
struct Scene;
}
namespace hrad::cli {
// Loads a scene for a command: progress per the global options, warnings
// printed on stderr. Errors carry the file name.
// With `radiosity`: a lit scene's vertex radiosity into it (its triangles
// as written, not merged into quads), left empty for any other scene.
Expected<Scene> LoadSceneForCommand(const std::string& path, const GlobalOptions& global,
                                    std::vector<glm::vec3>* radiosity = nullptr);
// The same for a command that needs polygons (solve, reference, render):
// a scene without any (an empty file, or meshes that no node uses) is
// refused, naming the file, instead of giving an empty result. Its polygon
// ids are in spatial order (scene/spatial_order.h), not the file's.
Expected<Scene> LoadSceneWithPolygons(const std::string& path, const GlobalOptions& global,
                                      std::vector<glm::vec3>* radiosity = nullptr);
}  // namespace hrad::cli
