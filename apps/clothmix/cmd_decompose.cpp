// clothmix decompose: decompose motions of one mesh by one FastICA (METHOD.md §4.1) and save the
// model: sources.npy (a × N), mixing.npy (m × a), unmixing.npy (a × m), mean.npy (m × 1),
// model.json (motions with frame ranges and fps, domain, components, variance, ICA report).
#include <filesystem>
#include <iostream>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/io/npy.hpp"
#include "clothmix/synth/decompose.hpp"
#include "commands.hpp"

namespace clothmix::cli {

namespace fs = std::filesystem;

namespace {

struct DecomposeArgs {
  std::vector<std::string> motions;
  std::string mesh;
  std::optional<int> components;
  std::optional<double> variance;
  std::optional<int> frames_per_component;
  std::string domain = "velocity";
  std::uint64_t seed = 1;
  int restarts = 1;
  std::string output;
};

nlohmann::json report_json(const ica::IcaReport& r) {
  return {{"components", r.components},
          {"explained_variance", r.explained_variance},
          {"component_variance", r.component_variance},
          {"iterations", r.iterations},
          {"final_change", r.final_change},
          {"converged", r.converged},
          {"negentropy", r.negentropy},
          {"restarts", r.restarts},
          {"restarts_disagree", r.restarts_disagree},
          {"restart_max_amari", r.restart_max_amari},
          {"whitening_route", r.whitening_route},
          {"seconds_whiten", r.seconds_whiten},
          {"seconds_fastica", r.seconds_fastica}};
}

void run(const DecomposeArgs& a, const GlobalOptions& global) {
  if (a.motions.empty()) throw UsageError("no motions given");
  synth::DecomposeOptions options;
  options.domain = synth::parse_domain(a.domain);
  if (a.components) {
    if (*a.components < 1) throw UsageError("-k must be at least 1");
    options.ica.components = *a.components;
  }
  if (a.variance) {
    if (!(*a.variance > 0 && *a.variance <= 1))
      throw UsageError("--variance must be in (0, 1], e.g. 0.999");
    options.ica.variance = *a.variance;
  }
  options.ica.seed = a.seed;
  options.ica.restarts = a.restarts;
  if (a.frames_per_component) {
    if (*a.frames_per_component < 0) throw UsageError("--frames-per-component must be ≥ 0");
    options.frames_per_component = *a.frames_per_component;
  }
  std::vector<mesh::Motion> motions;
  for (const auto& path : a.motions) {
    io::ReadOptions ro;
    ro.mesh_path = a.mesh;
    mesh::Motion m = io::read_motion(path, ro);
    m.name = fs::path(path).stem().string();
    motions.push_back(std::move(m));
  }
  ProgressPrinter printer(global);
  options.progress = printer.callback();
  const synth::Decomposition d = synth::decompose_motions(std::move(motions), options);
  printer.finish();
  for (const auto& w : d.warnings) std::cerr << "decompose: warning: " << w << "\n";
  if (!global.quiet)
    for (const auto& n : d.notes) std::cerr << "decompose: note: " << n << "\n";

  nlohmann::json json_motions = nlohmann::json::array();
  for (std::size_t k = 0; k < d.motions.size(); ++k) {
    const mesh::Motion& m = d.motions[k];
    json_motions.push_back({{"name", m.name},
                            {"path", a.motions[k]},
                            {"columns", {d.spans[k].offset, d.spans[k].offset + d.spans[k].frames}},
                            {"frames", m.frame_count()},
                            {"start_frame", m.start_frame},
                            {"fps", m.fps}});
  }
  const nlohmann::json model = {{"format", "clothmix-ica-model"},
                                {"version", 1},
                                {"domain", synth::to_string(d.domain)},
                                {"vertices", d.motions[0].vertex_count()},
                                {"rows", d.data.rows()},
                                {"columns", d.data.cols()},
                                {"components", d.component_count()},
                                {"retained_variance", d.model.report.explained_variance},
                                {"frames_per_component", options.frames_per_component},
                                {"notes", d.notes},
                                {"warnings", d.warnings},
                                {"seed", a.seed},
                                {"motions", json_motions},
                                {"files",
                                 {{"sources", "sources.npy"},
                                  {"mixing", "mixing.npy"},
                                  {"unmixing", "unmixing.npy"},
                                  {"mean", "mean.npy"}}},
                                {"ica", report_json(d.model.report)}};

  // Write everything; on failure remove what this run wrote (and the directory if it made it).
  const bool existed = fs::exists(a.output);
  std::error_code ec;
  fs::create_directories(a.output, ec);
  if (ec) throw IoError(a.output, "cannot create the model directory: " + ec.message());
  std::vector<std::string> written;
  try {
    const auto put = [&](const std::string& name, const Eigen::MatrixXd& m) {
      const std::string path = (fs::path(a.output) / name).string();
      io::write_npy_matrix(path, m);
      written.push_back(path);
    };
    put("sources.npy", d.model.sources);
    put("mixing.npy", d.model.mixing);
    put("unmixing.npy", d.model.unmixing);
    put("mean.npy", d.model.mean);
    const std::string json_path = (fs::path(a.output) / "model.json").string();
    const std::string text = model.dump(2);
    io::atomic_write(json_path, [&](std::ostream& os) { os << text << "\n"; });
    written.push_back(json_path);
  } catch (...) {
    for (const auto& p : written) fs::remove(p, ec);
    if (!existed) fs::remove(a.output, ec);
    throw;
  }
  if (!global.quiet)
    std::cerr << fmt::format(
        "decompose: {} motions, {} × {} data, {} components ({:.3f}% variance, {} iterations, "
        "{}) → {}\n",
        d.motion_count(), d.data.rows(), d.data.cols(), d.component_count(),
        100 * d.model.report.explained_variance, d.model.report.iterations,
        d.model.report.converged ? "converged" : "NOT converged", a.output);
}

}  // namespace

void register_decompose(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "decompose", "Decompose one or more motions of one mesh into independent components");
  auto a = std::make_shared<DecomposeArgs>();
  cmd->add_option("motions", a->motions, "Motions (caches or OBJ sequences) of one mesh")
      ->required();
  cmd->add_option("--mesh", a->mesh, "Topology OBJ for the caches (default STEM.obj beside each)");
  auto* k = cmd->add_option("-k,--components", a->components, "Number of components");
  auto* v = cmd->add_option("--variance", a->variance,
                            "Keep this fraction of the variance (default 0.999)");
  k->excludes(v);
  cmd->add_option("--frames-per-component", a->frames_per_component,
                  "Over-learning guard: at most one component per this many frames (default 10; "
                  "0 = off). Caps a variance-chosen count; an explicit -k above it warns");
  cmd->add_option("--domain", a->domain, "velocity (default) | position");
  cmd->add_option("--seed", a->seed, "FastICA seed (default 1)");
  cmd->add_option("--restarts", a->restarts, "FastICA runs from different starts (default 1)");
  cmd->add_option("-o,--output", a->output, "Model directory")->required();
  cmd->callback([a, &global] { run_command("decompose", [&] { run(*a, global); }); });
}

}  // namespace clothmix::cli
