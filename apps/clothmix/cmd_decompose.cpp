// clothmix decompose: Decompose one or more motions of one mesh into independent components.
// PLACEHOLDER until the synth work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_decompose(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand(
      "decompose", "Decompose one or more motions of one mesh into independent components");
  cmd->callback([] {
    run_command("decompose", [] {
      throw UsageError("'clothmix decompose' is not available in this build yet");
    });
  });
}

}  // namespace clothmix::cli
