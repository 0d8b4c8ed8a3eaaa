// clothmix blend: Run a mixing recipe (TOML) and write the result.
// PLACEHOLDER until the synth work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_blend(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand("blend", "Run a mixing recipe (TOML) and write the result");
  cmd->callback([] {
    run_command("blend",
                [] { throw UsageError("'clothmix blend' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
