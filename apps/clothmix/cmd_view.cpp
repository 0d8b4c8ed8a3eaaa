// clothmix view: Start the interactive mixing studio in the browser.
// PLACEHOLDER until the viewer work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_view(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand("view", "Start the interactive mixing studio in the browser");
  cmd->callback([] {
    run_command("view",
                [] { throw UsageError("'clothmix view' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
