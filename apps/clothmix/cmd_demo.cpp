// clothmix demo: the paper's results end to end on the shipped scenes (docs/demo.md).
#include <fmt/core.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli_support.hpp"
#include "clothmix/app/demo.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace {

struct DemoArgs {
  std::string output = "clothmix-demo";
  std::string scenes;
  std::string recipes;
  bool quick = false;
};

std::string command_line(const DemoArgs& a) {
  std::string s = "clothmix demo";
  if (a.quick) s += " --quick";
  s += " -o " + a.output;
  if (!a.scenes.empty()) s += " --scenes " + a.scenes;
  if (!a.recipes.empty()) s += " --recipes " + a.recipes;
  return s;
}

}  // namespace

void register_demo(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<DemoArgs>();
  auto* cmd = app.add_subcommand(
      "demo",
      "Run the paper's results on the shipped scenes: simulate the flag (gusty and in a breeze), "
      "mix in a "
      "designer motion (figures 5 and 6, a swap, per-frame and per-interval selection) and write "
      "the results, plots and report.md");
  cmd->add_option("-o,--output", args->output,
                  "Output directory (created; an earlier demo output there is replaced)")
      ->capture_default_str();
  cmd->add_flag("--quick", args->quick,
                "Small grids and few frames: a few seconds, for a first look and for tests");
  cmd->add_option("--scenes", args->scenes,
                  "Directory of the scenes (flag.toml); default: the shipped ones");
  cmd->add_option("--recipes", args->recipes,
                  "Directory of the demo recipes; default: the shipped examples/demo");
  cmd->callback([args, &global] {
    run_command("demo", [&] {
      ProgressPrinter printer(global);
      app::DemoOptions options;
      options.output_dir = args->output;
      options.quick = args->quick;
      options.scenes_dir = args->scenes;
      options.recipes_dir = args->recipes;
      options.source_dir = CLOTHMIX_SOURCE_DIR;
      options.command = command_line(*args);
      options.progress = printer.callback();
      const auto summary = app::run_demo(options);
      printer.finish();
      if (!global.quiet) {
        const auto report = std::filesystem::path(args->output) / "report.md";
        fmt::print(stderr, "clothmix demo: {} results, {} files in {:.1f} s; open {}\n",
                   summary.report.results.size(), summary.files.size(), summary.report.seconds,
                   report.string());
        for (const auto& f : summary.report.findings) fmt::print(stderr, "  - {}\n", f);
      }
    });
  });
}

}  // namespace clothmix::cli
