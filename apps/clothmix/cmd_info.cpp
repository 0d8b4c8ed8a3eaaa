// clothmix info: Print vertices, faces, frames, fps, bounding box and strain of a motion or mesh.
// PLACEHOLDER until the io work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_info(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand(
      "info", "Print vertices, faces, frames, fps, bounding box and strain of a motion or mesh");
  cmd->callback([] {
    run_command("info",
                [] { throw UsageError("'clothmix info' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
