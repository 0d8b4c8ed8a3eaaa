// clothmix simulate: Simulate a cloth scene (TOML) and write its cache.
// PLACEHOLDER until the sim work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_simulate(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand("simulate", "Simulate a cloth scene (TOML) and write its cache");
  cmd->callback([] {
    run_command("simulate",
                [] { throw UsageError("'clothmix simulate' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
