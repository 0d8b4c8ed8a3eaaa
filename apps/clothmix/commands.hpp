#pragma once
// Each sub-command registers itself on the top-level CLI11 app. The callback runs the command and
// throws clothmix errors; main() maps them to exit codes (cli_support.hpp).
#include <CLI/CLI.hpp>

namespace clothmix::cli {

struct GlobalOptions;

void register_info(CLI::App& app, const GlobalOptions& global);
void register_convert(CLI::App& app, const GlobalOptions& global);
void register_simulate(CLI::App& app, const GlobalOptions& global);
void register_ica(CLI::App& app, const GlobalOptions& global);
void register_decompose(CLI::App& app, const GlobalOptions& global);
void register_blend(CLI::App& app, const GlobalOptions& global);
void register_generate(CLI::App& app, const GlobalOptions& global);
void register_demo(CLI::App& app, const GlobalOptions& global);
void register_view(CLI::App& app, const GlobalOptions& global);

}  // namespace clothmix::cli
