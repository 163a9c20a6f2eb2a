#include "commands.h"

namespace hrad::cli {

void AddInfoCommand(CLI::App& app, const GlobalOptions& /*global*/, CommandList& commands) {
  CLI::App* sub = app.add_subcommand("info", "(not yet built)");
  commands.push_back({sub, [] { return ReportError(Status::Unsupported("info is not built yet")); }});
}

}  // namespace hrad::cli
