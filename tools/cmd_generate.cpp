#include "commands.h"

namespace hrad::cli {

void AddGenerateCommand(CLI::App& app, const GlobalOptions& /*global*/, CommandList& commands) {
  CLI::App* sub = app.add_subcommand("generate", "(not yet built)");
  commands.push_back({sub, [] { return ReportError(Status::Unsupported("generate is not built yet")); }});
}

}  // namespace hrad::cli
