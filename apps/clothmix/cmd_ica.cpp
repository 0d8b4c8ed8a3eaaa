// clothmix ica: Decompose a matrix (rows = signals, columns = samples) by FastICA.
// PLACEHOLDER until the ica work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_ica(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand(
      "ica", "Decompose a matrix (rows = signals, columns = samples) by FastICA");
  cmd->callback([] {
    run_command("ica",
                [] { throw UsageError("'clothmix ica' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
