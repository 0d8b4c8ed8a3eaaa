// clothmix blend: run a mixing recipe (TOML, docs/recipes.md) and write the result.
#include <filesystem>
#include <iostream>
#include <optional>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "clothmix/app/recipe.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace {

struct BlendArgs {
  std::string recipe;
  std::string output;
  std::string debug_dir;
  std::string input_dir;
  std::string output_dir;
  std::optional<int> frames;
  std::optional<int> resolution;
  bool no_outputs = false;
};

void run(const BlendArgs& a, const GlobalOptions& global) {
  app::RecipeOverrides overrides;
  overrides.input_dir = a.input_dir;
  overrides.scene_frames = a.frames;
  overrides.scene_resolution = a.resolution;
  const app::Recipe recipe = app::load_recipe(a.recipe, overrides);
  if (a.output.empty() && (recipe.outputs.empty() || a.no_outputs))
    throw UsageError("no output: give -o OUT.{pc2,mdd,npy,glb,obj} or [[outputs]] in the recipe");
  ProgressPrinter printer(global);
  app::RunOptions options;
  options.progress = printer.callback();
  options.output = a.output;
  options.write_outputs = !a.no_outputs;
  options.debug_dir = a.debug_dir;
  options.output_dir = a.output_dir;
  if (options.output_dir.empty() && !a.output.empty())
    options.output_dir = std::filesystem::path(a.output).parent_path().string();
  const app::RecipeResult result = app::run_recipe(recipe, options);
  printer.finish();
  const synth::Decomposition& d = *result.decomposition;
  for (const auto& w : d.warnings) std::cerr << "blend: warning: " << w << "\n";
  if (global.quiet) return;
  for (const auto& n : d.notes) std::cerr << "blend: note: " << n << "\n";
  std::cerr << fmt::format("blend: {} motions, {} components ({:.2f}% variance), {} edits\n",
                           d.motion_count(), d.component_count(),
                           100 * d.model.report.explained_variance, recipe.edits.size());
  for (std::size_t k = 0; k < result.synthesis.motions.size(); ++k) {
    const synth::MotionMeasures& m = result.measures[k];
    std::string rms;
    for (std::size_t r = 0; r < m.rms_to_inputs_mm.size(); ++r)
      rms += fmt::format("{}{} {:.1f} mm", r ? ", " : "", d.motions[r].name, m.rms_to_inputs_mm[r]);
    std::cerr << fmt::format(
        "blend: {}: max strain {:.2f}%, mean {:.3f}%, min height {:.3f} m; RMS to {}\n",
        result.synthesis.motions[k].name, 100 * m.max_strain, 100 * m.mean_strain, m.min_height,
        rms);
  }
  for (const auto& f : result.written) std::cerr << "blend: wrote " << f << "\n";
}

}  // namespace

void register_blend(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("blend", "Run a mixing recipe (TOML) and write the result");
  auto args = std::make_shared<BlendArgs>();
  cmd->add_option("recipe", args->recipe, "Recipe file (TOML, see docs/recipes.md)")->required();
  cmd->add_option("-o,--output", args->output,
                  "Write the first output (or the first edit's target) here: .pc2, .mdd, .npy, "
                  ".glb or .obj");
  cmd->add_option("--debug-dir", args->debug_dir,
                  "Also write edited_sources.npy (s', a × N), selection.npy (q) and plans.json");
  cmd->add_option("--input-dir", args->input_dir,
                  "Resolve the recipe's motion paths against this directory");
  cmd->add_option("--output-dir", args->output_dir,
                  "Directory the recipe's [[outputs]] are written to (default: that of -o, or the "
                  "current directory)");
  cmd->add_option("--frames", args->frames, "Override the frame count of every scene motion");
  cmd->add_option("--resolution", args->resolution,
                  "Override the grid resolution of every scene motion");
  cmd->add_flag("--no-outputs", args->no_outputs, "Do not write the recipe's [[outputs]]");
  cmd->callback([args, &global] { run_command("blend", [&] { run(*args, global); }); });
}

}  // namespace clothmix::cli
