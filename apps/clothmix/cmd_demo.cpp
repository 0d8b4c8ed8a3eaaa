// clothmix demo: Run the shipped demo.
// PLACEHOLDER until the synth work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_demo(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand("demo", "Run the shipped demo");
  cmd->callback([] {
    run_command("demo",
                [] { throw UsageError("'clothmix demo' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
