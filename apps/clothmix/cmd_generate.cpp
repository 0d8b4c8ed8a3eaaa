// clothmix generate: a procedural designer motion (wave, sway, twist) of a mesh or a grid flag.
#include <filesystem>
#include <iostream>
#include <optional>
#include <regex>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/synth/generate.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace {

struct GenerateArgs {
  std::string mesh;
  std::string grid;
  std::vector<double> size{2.0, 1.2};
  double height = 2.0;
  std::string kind = "wave";
  std::string direction = "z";
  std::string along = "x";
  synth::GenerateOptions options;
  std::string output;
};

void run(GenerateArgs a, const GlobalOptions& global) {
  if (a.mesh.empty() == a.grid.empty())
    throw UsageError("give either a mesh (MESH.obj) or --grid NxM");
  const std::string ext = std::filesystem::path(a.output).extension().string();
  if (ext != ".pc2" && ext != ".mdd" && ext != ".npy" && ext != ".glb" && ext != ".obj")
    throw UsageError(
        fmt::format("output '{}': expected a .pc2, .mdd, .npy, .glb or .obj file", a.output));
  mesh::TriMesh rest;
  if (!a.grid.empty()) {
    std::smatch m;
    if (!std::regex_match(a.grid, m, std::regex(R"((\d+)[xX](\d+))")))
      throw UsageError("--grid '" + a.grid + "' (expected NxM, e.g. 17x11)");
    if (a.size.size() != 2 || !(a.size[0] > 0) || !(a.size[1] > 0))
      throw UsageError("--size expects two positive numbers W H (metres)");
    // A flag: a vertical sheet, u along +X from the pinned edge at x = 0, hanging from `height`.
    rest = mesh::make_grid({.nx = std::stoi(m[1]),
                            .ny = std::stoi(m[2]),
                            .width = a.size[0],
                            .height = a.size[1],
                            .plane = mesh::GridPlane::XY,
                            .origin = Vec3(0, a.height, 0)});
  } else {
    rest = io::read_obj(a.mesh);
  }
  a.options.kind = synth::parse_generator_kind(a.kind);
  a.options.direction = synth::parse_axis(a.direction);
  a.options.along = synth::parse_axis(a.along);
  a.options.name = std::filesystem::path(a.output).stem().string();
  const mesh::Motion motion = synth::generate(rest, a.options);
  io::write_motion(a.output, motion);
  if (!global.quiet)
    std::cerr << fmt::format("generate: wrote {} ({} {}, {} vertices, {} frames at {} fps)\n",
                             a.output, a.kind, synth::to_string(a.options.direction),
                             motion.vertex_count(), motion.frame_count(), motion.fps);
}

}  // namespace

void register_generate(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("generate", "Generate a procedural designer motion for a mesh");
  auto a = std::make_shared<GenerateArgs>();
  cmd->add_option("mesh", a->mesh, "Rest mesh (OBJ); or use --grid");
  cmd->add_option("--grid", a->grid, "Make a flag grid of N×M vertices instead (e.g. 17x11)");
  cmd->add_option("--size", a->size, "Grid width and height in metres (default 2 1.2)")
      ->expected(2);
  cmd->add_option("--top", a->height, "Grid: height of the top edge, metres (default 2)");
  cmd->add_option("--kind", a->kind, "wave | sway | twist (default wave)");
  cmd->add_option("--amplitude", a->options.amplitude,
                  "Wave: metres at the free edge; sway, twist: radians (default 0.1)");
  cmd->add_option("--period", a->options.period, "Seconds per cycle (default 1)");
  cmd->add_option("--wavelength", a->options.wavelength,
                  "Wave: metres (default: the cloth's length)");
  cmd->add_option("--direction", a->direction, "Displacement direction x|y|z (default z)");
  cmd->add_option("--along", a->along,
                  "Distance axis from the pinned edge at its minimum, x|y|z (default x)");
  cmd->add_option("--frames", a->options.frames, "Number of frames (default 120)");
  cmd->add_option("--fps", a->options.fps, "Frames per second (default 24)");
  cmd->add_option("--phase", a->options.phase, "Phase, radians (default 0)");
  cmd->add_option("--ramp", a->options.ramp, "Seconds of smooth fade-in (default 0)");
  cmd->add_option("-o,--output", a->output, "Output: .pc2, .mdd, .npy, .glb or .obj")->required();
  cmd->callback([a, &global] { run_command("generate", [&] { run(*a, global); }); });
}

}  // namespace clothmix::cli
