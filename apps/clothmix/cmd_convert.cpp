// clothmix convert: convert a motion or mesh between OBJ (single or numbered sequence), PC2, MDD,
// NPY and GLB (write only), the formats chosen by the file extensions.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <optional>
#include <string>

#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace {

struct ConvertArgs {
  std::string in;
  std::string out;
  std::string mesh;
  std::optional<double> fps;
  std::string up = "y";
  std::string in_up = "y";
  std::string handedness = "right";
  std::string in_handedness = "right";
  double scale = 1.0;
  bool no_topology = false;
};

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void run_convert(const ConvertArgs& args, const GlobalOptions& global) {
  const std::string out_ext = lower_extension(args.out);
  io::ReadOptions read;
  read.mesh_path = args.mesh;
  read.fps = args.fps;
  read.axes.up = io::parse_up_axis(args.in_up);
  read.axes.handedness = io::parse_handedness(args.in_handedness);
  // Cache-to-cache conversion needs no faces; OBJ and GLB output do.
  read.require_mesh = out_ext == ".obj" || out_ext == ".glb";
  const mesh::Motion motion = io::read_motion(args.in, read);

  io::WriteOptions write;
  write.axes.up = io::parse_up_axis(args.up);
  write.axes.handedness = io::parse_handedness(args.handedness);
  write.axes.scale = 1.0 / args.scale;
  write.write_topology_obj = !args.no_topology;
  io::write_motion(args.out, motion, write);
  if (!global.quiet) {
    fmt::print(stderr, "clothmix convert: wrote {} ({} vertices, {} triangles, {} frames)\n",
               args.out, motion.vertex_count(), motion.mesh.F.cols(), motion.frame_count());
  }
}

}  // namespace

void register_convert(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "convert",
      "Convert between OBJ (single or numbered sequence), PC2, MDD, NPY and GLB by extension. "
      "A .pc2/.mdd/.npy input takes its topology from --mesh or STEM.obj beside it; a "
      ".pc2/.mdd/.npy output also gets OUT_STEM.obj (frame 0) unless --no-topology. An OBJ "
      "output of several frames is a sequence OUT_STEM.NNNN.obj.");
  auto args = std::make_shared<ConvertArgs>();
  cmd->add_option("IN", args->in, "Input motion or mesh (.obj, .pc2, .mdd, .npy)")->required();
  cmd->add_option("OUT", args->out, "Output (.obj, .pc2, .mdd, .npy, .glb)")->required();
  cmd->add_option("--mesh", args->mesh, "Topology OBJ for a vertex-cache input");
  cmd->add_option("--fps", args->fps, "Frame rate of the input (PC2, NPY and OBJ store none)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--up", args->up, "Up axis of OUT: y (default) or z (Blender)")
      ->check(CLI::IsMember({"y", "z", "Y", "Z"}));
  cmd->add_option("--in-up", args->in_up, "Up axis of IN: y (default) or z")
      ->check(CLI::IsMember({"y", "z", "Y", "Z"}));
  cmd->add_option("--handedness", args->handedness, "Handedness of OUT: right (default) or left")
      ->check(CLI::IsMember({"right", "left"}));
  cmd->add_option("--in-handedness", args->in_handedness,
                  "Handedness of IN: right (default) or left (LightWave MDD)")
      ->check(CLI::IsMember({"right", "left"}));
  cmd->add_option("--scale", args->scale, "OUT units per metre (e.g. 100 for centimetres)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-topology", args->no_topology,
                "Do not write OUT_STEM.obj beside a .pc2/.mdd/.npy output");
  cmd->callback([args, &global] { run_command("convert", [&] { run_convert(*args, global); }); });
}

}  // namespace clothmix::cli
