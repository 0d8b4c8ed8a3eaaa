// clothmix convert: Convert between OBJ, OBJ sequences, PC2, MDD, NPY and GLB.
// PLACEHOLDER until the io work lands: registers the command so the CLI links.
#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

void register_convert(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd =
      app.add_subcommand("convert", "Convert between OBJ, OBJ sequences, PC2, MDD, NPY and GLB");
  cmd->callback([] {
    run_command("convert",
                [] { throw UsageError("'clothmix convert' is not available in this build yet"); });
  });
}

}  // namespace clothmix::cli
