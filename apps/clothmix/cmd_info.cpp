// clothmix info: print vertices, faces, frames, fps, bounding box and strain against frame 0 of a
// motion (OBJ sequence, PC2, MDD, NPY) or a single OBJ mesh, as text or JSON.
#include <fmt/format.h>

#include <filesystem>
#include <optional>
#include <string>

#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace {

struct InfoArgs {
  std::string file;
  std::string mesh;
  std::string in_up = "y";
  std::string in_handedness = "right";
  std::optional<double> fps;
  bool json = false;
};

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<int>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

void run_info(const InfoArgs& args) {
  io::ReadOptions options;
  options.mesh_path = args.mesh;
  options.fps = args.fps;
  options.axes.up = io::parse_up_axis(args.in_up);
  options.axes.handedness = io::parse_handedness(args.in_handedness);
  options.require_mesh = false;
  const mesh::Motion m = io::read_motion(args.file, options);

  const auto [lo, hi] = mesh::bounding_box(m.X);
  const bool has_faces = m.mesh.F.cols() > 0;
  std::optional<mesh::StrainStats> strain;
  if (has_faces) {
    const auto topo = mesh::build_topology(m.mesh.F, m.vertex_count());
    const Points rest = frame_points(m.X, 0);
    const Eigen::VectorXd l0 = mesh::edge_lengths(rest, topo.edges);
    // Edges of zero rest length have no strain; leave them out.
    std::vector<int> keep;
    for (Index e = 0; e < l0.size(); ++e)
      if (l0(e) > 0) keep.push_back(static_cast<int>(e));
    Eigen::Matrix2Xi edges(2, static_cast<Index>(keep.size()));
    Eigen::VectorXd rest_lengths(static_cast<Index>(keep.size()));
    for (std::size_t k = 0; k < keep.size(); ++k) {
      edges.col(static_cast<Index>(k)) = topo.edges.col(keep[k]);
      rest_lengths(static_cast<Index>(k)) = l0(keep[k]);
    }
    if (!keep.empty()) strain = mesh::animation_strain(m.X, edges, rest_lengths);
  }
  const std::string format = std::filesystem::path(args.file).extension().string();
  if (args.json) {
    std::string out = "{\n";
    out += fmt::format("  \"file\": {},\n", json_string(args.file));
    out += fmt::format("  \"format\": {},\n", json_string(format.empty() ? "" : format.substr(1)));
    out += fmt::format("  \"vertices\": {},\n", m.vertex_count());
    out += has_faces ? fmt::format("  \"faces\": {},\n", m.mesh.F.cols())
                     : std::string("  \"faces\": null,\n");
    out += fmt::format("  \"frames\": {},\n", m.frame_count());
    out += fmt::format("  \"fps\": {},\n", m.fps);
    out += fmt::format("  \"start_frame\": {},\n", m.start_frame);
    out += fmt::format("  \"has_uv\": {},\n", m.mesh.has_uv() ? "true" : "false");
    out += fmt::format("  \"bbox_min\": [{}, {}, {}],\n", lo.x(), lo.y(), lo.z());
    out += fmt::format("  \"bbox_max\": [{}, {}, {}],\n", hi.x(), hi.y(), hi.z());
    if (strain) {
      out += fmt::format("  \"strain_vs_frame0\": {{\"max\": {}, \"mean\": {}, \"p99\": {}}}\n",
                         strain->max, strain->mean, strain->p99);
    } else {
      out += "  \"strain_vs_frame0\": null\n";
    }
    out += "}\n";
    fmt::print("{}", out);
    return;
  }
  fmt::print("file:       {}\n", args.file);
  fmt::print("vertices:   {}\n", m.vertex_count());
  if (has_faces) {
    fmt::print("faces:      {} triangles{}\n", m.mesh.F.cols(), m.mesh.has_uv() ? ", with uv" : "");
  } else {
    fmt::print("faces:      unknown (no topology: pass --mesh OBJ)\n");
  }
  fmt::print("frames:     {} (start frame {}, {} fps, {:.3f} s)\n", m.frame_count(), m.start_frame,
             m.fps, static_cast<double>(m.frame_count()) / m.fps);
  fmt::print("bbox min:   {:.6g} {:.6g} {:.6g}\n", lo.x(), lo.y(), lo.z());
  fmt::print("bbox max:   {:.6g} {:.6g} {:.6g}\n", hi.x(), hi.y(), hi.z());
  if (strain) {
    fmt::print("strain vs frame 0: max {:.6g}, mean {:.6g}, p99 {:.6g}\n", strain->max,
               strain->mean, strain->p99);
  } else {
    fmt::print("strain vs frame 0: n/a (no faces)\n");
  }
}

}  // namespace

void register_info(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand(
      "info",
      "Print vertices, faces, frames, fps, bounding box and strain (against frame 0) of a motion "
      "(OBJ sequence, .pc2, .mdd, .npy) or a single OBJ mesh");
  auto args = std::make_shared<InfoArgs>();
  cmd->add_option("FILE", args->file, "Motion or mesh file (.obj, .pc2, .mdd, .npy)")->required();
  cmd->add_option("--mesh", args->mesh,
                  "Topology for a vertex cache (default: STEM.obj beside FILE, if present)");
  cmd->add_option("--fps", args->fps, "Frame rate to assume (PC2, NPY and OBJ store none)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--in-up", args->in_up, "Up axis of FILE: y or z")
      ->check(CLI::IsMember({"y", "z", "Y", "Z"}));
  cmd->add_option("--in-handedness", args->in_handedness, "Handedness of FILE: right or left")
      ->check(CLI::IsMember({"right", "left"}));
  cmd->add_flag("--json", args->json, "Print one JSON object instead of text");
  cmd->callback([args] { run_command("info", [&] { run_info(*args); }); });
}

}  // namespace clothmix::cli
