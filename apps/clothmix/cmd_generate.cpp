// clothmix generate: Generate a procedural designer motion for a mesh.
// PLACEHOLDER until the synth work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_generate(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand("generate", "Generate a procedural designer motion for a mesh");
  cmd->callback([] {
    run_command("generate",
                [] { throw UsageError("'clothmix generate' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
