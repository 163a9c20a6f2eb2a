#include "commands.h"

namespace hrad::cli {

void AddRenderCommand(CLI::App& app, const GlobalOptions& /*global*/, CommandList& commands) {
  CLI::App* sub = app.add_subcommand("render", "(not yet built)");
  commands.push_back({sub, [] { return ReportError(Status::Unsupported("render is not built yet")); }});
}

}  // namespace hrad::cli
