// clothmix simulate: simulate a cloth scene (TOML) and write its cache, the topology OBJ and a
// JSON sidecar (parameters, per-frame statistics, timings).
#include <fmt/format.h>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>

#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/simulator.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace {

struct SimulateArgs {
  std::string scene;
  std::string output;
  std::optional<int> frames;
  std::optional<int> resolution;
  std::optional<int> steps;
  std::optional<std::uint64_t> seed;
  std::optional<std::string> material;
  bool keep_partial = false;
  bool no_sidecar = false;
};

std::string with_suffix(const std::string& path, const std::string& tag) {
  std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + tag + p.extension().string())).string();
}

void run(const SimulateArgs& a, const GlobalOptions& global) {
  std::string out = a.output;
  if (out.empty()) out = std::filesystem::path(a.scene).stem().string() + ".pc2";
  const std::string ext = std::filesystem::path(out).extension().string();
  if (ext != ".pc2" && ext != ".mdd" && ext != ".npy" && ext != ".glb")
    throw UsageError(fmt::format("output '{}': expected a .pc2, .mdd, .npy or .glb file", out));
  if (a.frames && *a.frames < 1) throw UsageError("--frames must be at least 1");
  sim::SceneOverrides o;
  o.frames = a.frames;
  o.resolution = a.resolution;
  o.steps_per_frame = a.steps;
  o.seed = a.seed;
  o.material = a.material;
  const sim::Scene scene = sim::load_scene(a.scene, o);
  if (global.verbose)
    std::cerr << fmt::format("simulate: {} vertices, {} triangles, {} frames at {} fps, {}\n",
                             scene.mesh.vertex_count(), scene.mesh.triangle_count(), scene.frames,
                             scene.fps, scene.material.name);
  ProgressPrinter printer(global);
  sim::SimulateOptions so;
  so.progress = printer.callback();
  so.keep_partial = a.keep_partial;
  const sim::SimResult result = sim::simulate(scene, so);
  printer.finish();
  const std::string target = result.diverged ? with_suffix(out, ".partial") : out;
  io::write_motion(target, result.motion);
  if (!a.no_sidecar) {
    const std::filesystem::path side = std::filesystem::path(target).replace_extension(".json");
    sim::write_sidecar_json(side.string(), scene, result, target);
  }
  if (result.diverged) {
    std::cerr << fmt::format("simulate: kept {} frames in {}\n", result.motion.X.cols(), target);
    throw SimulationDiverged(result.diverged_frame, result.divergence_cause);
  }
  if (!global.quiet) {
    double max_strain = 0;
    int cg = 0, steps = 0;
    for (const auto& f : result.frames) {
      max_strain = std::max(max_strain, f.max_strain);
      cg += f.cg_iterations;
      steps += f.steps;
    }
    const double per_frame = result.seconds / std::max<double>(1, result.frames.size() - 1);
    std::cerr << fmt::format(
        "simulate: wrote {} ({} frames, {:.1f} ms/frame, {} steps, {} CG its, max strain "
        "{:.2f}%)\n",
        target, result.motion.X.cols(), 1000 * per_frame, steps, cg, 100 * max_strain);
    if (scene.solver.self_collision) {
      long pairs = 0, crossings = 0;
      int first_crossing = -1;
      double min_self = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < result.frames.size(); ++k) {
        const auto& f = result.frames[k];
        pairs += f.self_collision_pairs;
        min_self = std::min(min_self, f.min_self_distance);
        crossings += f.crossings_left;
        if (f.crossings_left > 0 && first_crossing < 0) first_crossing = static_cast<int>(k);
      }
      std::cerr << fmt::format(
          "simulate: self-collision corrected {} pairs (vertex-triangle and edge-edge); closest "
          "vertex-triangle approach {}\n",
          pairs,
          std::isfinite(min_self) ? fmt::format("{:.1f} mm", 1000 * min_self)
                                  : std::string("beyond 4 x self_thickness"));
      if (crossings > 0)
        std::cerr << fmt::format(
            "simulate: warning: steps kept at the step-size floor left {} edge(s) through the "
            "cloth, the first at frame {} (crossings_left in the sidecar; a larger "
            "solver.max_halvings lets such steps be halved further)\n",
            crossings, first_crossing);
    }
  }
}

}  // namespace

void register_simulate(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("simulate", "Simulate a cloth scene (TOML) and write its cache");
  auto args = std::make_shared<SimulateArgs>();
  cmd->add_option("scene", args->scene, "Scene file (TOML, see docs/simulation.md)")->required();
  cmd->add_option("-o,--output", args->output,
                  "Output cache: .pc2, .mdd, .npy or .glb (default SCENE_STEM.pc2); the topology "
                  "OBJ and a JSON sidecar are written beside it");
  cmd->add_option("--frames", args->frames, "Number of output frames (including frame 0)");
  cmd->add_option("--resolution", args->resolution, "Grid vertices per side (grid cloth only)");
  cmd->add_option("--steps", args->steps, "Implicit steps per frame");
  cmd->add_option("--seed", args->seed, "Seed (wind gusts)");
  cmd->add_option("--material", args->material,
                  "Material preset: cotton, silk, denim, leather, paper, foil");
  cmd->add_flag("--keep-partial", args->keep_partial,
                "On divergence keep the frames so far in OUT_STEM.partial.EXT (exit code 5)");
  cmd->add_flag("--no-sidecar", args->no_sidecar, "Do not write the JSON sidecar");
  cmd->callback([args, &global] { run_command("simulate", [&] { run(*args, global); }); });
}

}  // namespace clothmix::cli
