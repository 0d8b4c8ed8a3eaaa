#include "clothmix/app/demo.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <system_error>

#include "clothmix/app/plot.hpp"
#include "clothmix/app/recipe.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/version.hpp"

namespace clothmix::app {

namespace fs = std::filesystem;

std::vector<DemoItem> demo_items() {
  return {
      {"fig5", "Figure 5: natural flutter + artificial motion"},
      {"fig6_constrained", "Figure 6 (left): weighted mix with α + pβ = 1"},
      {"fig6_unconstrained", "Figure 6 (right): the same mix without the constraint"},
      {"swap", "Swap of all components between two simulations (Shapiro et al.)"},
      {"swap_per_frame", "Swap of the dominant components per frame (p = 0.7)"},
      {"select_frame_p70", "Per-frame selection, p = 0.7"},
      {"select_frame_p95", "Per-frame selection, p = 0.95"},
      {"select_interval_p70", "Per-interval selection, p = 0.7"},
      {"select_interval_p95", "Per-interval selection, p = 0.95"},
      {"identity", "Identity check: α = 1, β = 0"},
      {"drape_mix", "Two simulated drapes mixed: 0.7 cotton + 0.3 silk"},
      {"drape_swap", "Swap between the two drapes, per frame (p = 0.9)"},
  };
}

std::string find_demo_dir(const std::string& relative, const std::string& source_dir,
                          const std::string& exe_path) {
  std::vector<fs::path> candidates;
  std::error_code ec;
  fs::path exe = exe_path.empty() ? fs::read_symlink("/proc/self/exe", ec) : fs::path(exe_path);
  if (!exe.empty()) {
    candidates.push_back(exe.parent_path() / ".." / "share" / "clothmix" / relative);
  }
  if (!source_dir.empty()) candidates.push_back(fs::path(source_dir) / relative);
  std::string tried;
  for (const auto& c : candidates) {
    if (fs::is_directory(c, ec)) return fs::weakly_canonical(c, ec).string();
    tried += (tried.empty() ? "" : ", ") + c.lexically_normal().string();
  }
  throw UsageError(
      fmt::format("cannot find the shipped '{}' directory (looked in: {}); pass it "
                  "explicitly",
                  relative, tried.empty() ? "nowhere" : tried));
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The work directory beside the output; removed on destruction unless released.
class WorkDir {
 public:
  explicit WorkDir(const fs::path& target) {
    const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    fs::create_directories(parent, ec);
    for (int attempt = 0; attempt < 100; ++attempt) {
      const fs::path p =
          parent / fmt::format(".{}.tmp-{}-{}", target.filename().string(), ::getpid(), attempt);
      if (fs::create_directory(p, ec)) {
        path_ = p;
        return;
      }
    }
    throw IoError(target.string(), "cannot create a temporary directory beside it");
  }
  ~WorkDir() {
    if (!path_.empty()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  WorkDir(const WorkDir&) = delete;
  WorkDir& operator=(const WorkDir&) = delete;
  const fs::path& path() const { return path_; }
  void release() { path_.clear(); }

 private:
  fs::path path_;
};

// An existing output directory may be replaced only when it is empty or an earlier demo's output.
void check_output_dir(const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) {
    throw UsageError(fmt::format("output '{}' exists and is not a directory", out.string()));
  }
  if (fs::is_empty(out, ec) || fs::exists(out / "report.json", ec)) return;
  throw UsageError(fmt::format(
      "output directory '{}' is not empty and holds no earlier demo output (no report.json); "
      "choose another with -o",
      out.string()));
}

void move_into_place(WorkDir& work, const fs::path& out) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    fs::remove_all(out, ec);
    if (ec) throw IoError(out.string(), "cannot replace the earlier demo output: " + ec.message());
  }
  fs::rename(work.path(), out, ec);
  if (ec)
    throw IoError(out.string(), "cannot move the finished output into place: " + ec.message());
  work.release();
}

// Progress: the demo's own stage plus every recipe event tagged with the recipe id.
ProgressCallback tagged(const ProgressCallback& cb, const std::string& id) {
  if (!cb) return {};
  return [cb, id](const ProgressEvent& e) {
    return cb({e.stage, e.fraction, e.detail.empty() ? id : id + ": " + e.detail});
  };
}

ReportMeasures to_report(const synth::MotionMeasures& m) {
  return {m.max_strain, m.mean_strain, m.p99_strain,
          m.min_height, m.max_stretch, m.max_compression};
}

// Per-frame max edge strain of a motion against its mesh's rest lengths (mesh.V).
std::vector<double> strain_per_frame(const mesh::Motion& m) {
  const auto topo = mesh::build_topology(m.mesh.F, m.mesh.vertex_count());
  const Eigen::VectorXd rest = mesh::edge_lengths(m.mesh.V, topo.edges);
  std::vector<double> out(static_cast<std::size_t>(m.frame_count()));
  for (Index j = 0; j < m.frame_count(); ++j) {
    const Points V = frame_points(m.X, j);
    out[static_cast<std::size_t>(j)] = 100 * mesh::edge_strain(V, topo.edges, rest).maxCoeff();
  }
  return out;
}

struct RunRecord {
  DemoItem item;
  Recipe recipe;
  RecipeResult result;
  ReportResult report;
};

// Writes `motion` as DIR/stem.pc2 (+ stem.obj topology) and DIR/stem.glb; returns the relative
// paths written.
std::vector<std::string> write_outputs(const fs::path& root, const std::string& sub,
                                       const std::string& stem, const mesh::Motion& motion) {
  fs::create_directories(root / sub);
  const std::string base = sub + "/" + stem;
  io::write_motion((root / (base + ".pc2")).string(), motion);
  io::write_motion((root / (base + ".glb")).string(), motion);
  std::vector<std::string> files = {base + ".pc2", base + ".obj", base + ".glb"};
  for (auto it = files.begin(); it != files.end();) {
    it = fs::exists(root / *it) ? it + 1 : files.erase(it);
  }
  return files;
}

const RunRecord* find_run(const std::vector<RunRecord>& runs, const std::string& id) {
  for (const auto& r : runs) {
    if (r.item.id == id) return &r;
  }
  return nullptr;
}

const ReportSelection* first_selection(const std::vector<RunRecord>& runs, const std::string& id) {
  const RunRecord* r = find_run(runs, id);
  return r && !r->report.selections.empty() ? &r->report.selections.front() : nullptr;
}

// Plot 1: the leading components over the concatenated timeline of a decomposition, with the
// motion boundaries and the edited ranges of `run` marked.
LinePlot components_plot(const RunRecord& run, int leading) {
  const auto& d = *run.result.decomposition;
  LinePlot plot;
  plot.title = fmt::format("Leading independent components of {} ({} of {}, {} domain)",
                           run.item.id, std::min<Index>(leading, d.component_count()),
                           d.component_count(), synth::to_string(d.domain));
  plot.x_label = "column of the concatenated timeline (frames of each motion in turn)";
  plot.panel_height = 110;
  const Index a = std::min<Index>(leading, d.component_count());
  for (Index i = 0; i < a; ++i) {
    const auto row = d.model.sources.row(i);
    PlotSeries s;
    s.label = i == 0 ? "s_i over all columns" : "";
    s.y.resize(static_cast<std::size_t>(row.size()));
    for (Index j = 0; j < row.size(); ++j) s.y[static_cast<std::size_t>(j)] = row(j);
    s.color = "#4e79a7";
    plot.panels.push_back({.y_label = fmt::format("IC {}", i + 1), .series = {s}});
  }
  for (int k = 0; k < d.motion_count(); ++k) {
    plot.markers.push_back({.x = static_cast<double>(d.spans[k].offset),
                            .label = run.recipe.motions[static_cast<std::size_t>(k)].name});
  }
  for (const auto& plan : run.result.synthesis.plans) {
    const double t0 = static_cast<double>(d.column(plan.target, plan.target_frames.begin));
    plot.spans.push_back({.x0 = t0,
                          .x1 = t0 + static_cast<double>(plan.target_frames.size()),
                          .label = "edited",
                          .color = "#f4c542"});
    for (const auto& refs : plan.refs) {
      if (refs.empty()) continue;
      double lo = static_cast<double>(refs.front().col0), hi = lo;
      for (const auto& r : refs) {
        lo = std::min(lo, static_cast<double>(r.col0));
        hi = std::max(hi, static_cast<double>(r.col1));
      }
      plot.spans.push_back({.x0 = lo, .x1 = hi + 1, .label = "source", .color = "#59a14f"});
    }
  }
  return plot;
}

// Plot 2: components selected per edited frame, per-frame and per-interval, p = 0.7 and 0.95.
LinePlot selection_plot(const std::vector<RunRecord>& runs) {
  LinePlot plot;
  plot.title = "Components selected at each edited frame";
  plot.x_label = "target frame";
  plot.panel_height = 150;
  const std::vector<std::pair<std::string, std::string>> panels = {
      {"per frame (6)-(8)", "select_frame"}, {"per interval (9)", "select_interval"}};
  for (const auto& [label, prefix] : panels) {
    PlotPanel panel{.y_label = label, .y_from_zero = true};
    for (const auto& [suffix, name] : {std::pair{"_p70", "p = 0.7"}, {"_p95", "p = 0.95"}}) {
      const ReportSelection* s = first_selection(runs, prefix + suffix);
      if (!s) continue;
      PlotSeries series{.label = name, .y = s->per_frame, .step = true};
      for (std::size_t j = 0; j < s->per_frame.size(); ++j) {
        series.x.push_back(static_cast<double>(s->first_frame) + static_cast<double>(j));
      }
      panel.series.push_back(series);
    }
    if (!panel.series.empty()) plot.panels.push_back(panel);
  }
  return plot;
}

// Plot 3: max edge strain per frame of fig. 6 with and without the constraint, and the flag.
LinePlot strain_plot(const std::vector<RunRecord>& runs) {
  LinePlot plot;
  plot.title = "Figure 6: largest edge strain per frame";
  plot.x_label = "frame";
  plot.panel_height = 220;
  PlotPanel panel{.y_label = "max edge strain %", .y_from_zero = true};
  const RunRecord* c = find_run(runs, "fig6_constrained");
  const RunRecord* u = find_run(runs, "fig6_unconstrained");
  if (c && !c->result.synthesis.motions.empty()) {
    const auto& d = *c->result.decomposition;
    const int target = c->result.synthesis.edited_motions.front();
    panel.series.push_back({.label = d.motions[static_cast<std::size_t>(target)].name + " (input)",
                            .y = strain_per_frame(d.motions[static_cast<std::size_t>(target)]),
                            .color = "#999999"});
    panel.series.push_back({.label = "with α + pβ = 1",
                            .y = strain_per_frame(c->result.synthesis.motions.front()),
                            .color = "#4e79a7"});
    for (const auto& plan : c->result.synthesis.plans) {
      plot.spans.push_back({.x0 = static_cast<double>(plan.target_frames.begin),
                            .x1 = static_cast<double>(plan.target_frames.end),
                            .label = "edited"});
    }
  }
  if (u && !u->result.synthesis.motions.empty()) {
    panel.series.push_back({.label = "without",
                            .y = strain_per_frame(u->result.synthesis.motions.front()),
                            .color = "#e15759"});
  }
  if (!panel.series.empty()) plot.panels.push_back(panel);
  return plot;
}

// Plot 4: max and mean strain of every result and input.
BarChart strain_bars(const DemoReport& report) {
  BarChart chart;
  chart.title = "Edge strain of the inputs and of every result";
  chart.y_label = "edge strain %";
  chart.series = {"max", "99th percentile", "mean"};
  chart.values.assign(3, {});
  auto add = [&](const std::string& name, const ReportMeasures& m) {
    chart.categories.push_back(name);
    chart.values[0].push_back(100 * m.max_strain);
    chart.values[1].push_back(100 * m.p99_strain);
    chart.values[2].push_back(100 * m.mean_strain);
  };
  for (const auto& in : report.inputs) add(in.name, in.measures);
  for (const auto& r : report.results) add(r.id, r.measures);
  chart.width = std::max(960, 110 * static_cast<int>(chart.categories.size()));
  return chart;
}

double result_difference(const RunRecord* a, const RunRecord* b) {
  if (!a || !b || a->result.synthesis.motions.empty() || b->result.synthesis.motions.empty()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const auto& x = a->result.synthesis.motions.front().X;
  const auto& y = b->result.synthesis.motions.front().X;
  if (x.rows() != y.rows() || x.cols() != y.cols()) return std::numeric_limits<double>::quiet_NaN();
  return 1000 * mesh::rms_vertex_distance(x, y);
}

const ReportDifference* difference_to(const ReportResult& r, const std::string& motion) {
  for (const auto& d : r.differences) {
    if (d.motion == motion) return &d;
  }
  return nullptr;
}

// p = 0.7 vs 0.95 of the per-frame and per-interval selections (METHOD.md §4.4).
std::vector<ReportThreshold> threshold_comparisons(const std::vector<RunRecord>& runs) {
  std::vector<ReportThreshold> out;
  for (const std::string kind : {"frame", "interval"}) {
    const RunRecord* a = find_run(runs, "select_" + kind + "_p70");
    const RunRecord* b = find_run(runs, "select_" + kind + "_p95");
    const ReportSelection* sa = first_selection(runs, "select_" + kind + "_p70");
    const ReportSelection* sb = first_selection(runs, "select_" + kind + "_p95");
    if (!a || !b || !sa || !sb) continue;
    const auto* da = difference_to(a->report, a->report.target);
    const auto* db = difference_to(b->report, b->report.target);
    if (!da || !db) continue;
    ReportThreshold t;
    t.selection = "per_" + kind;
    t.low = a->item.id;
    t.high = b->item.id;
    t.p_low = sa->p;
    t.p_high = sb->p;
    t.between_mm = result_difference(a, b);
    t.low_to_target_mm = da->rms_mm;
    t.high_to_target_mm = db->rms_mm;
    const double effect = 0.5 * (da->rms_mm + db->rms_mm);
    t.ratio = effect > 0 ? t.between_mm / effect : std::numeric_limits<double>::quiet_NaN();
    out.push_back(t);
  }
  return out;
}

std::vector<std::string> findings(const std::vector<RunRecord>& runs) {
  std::vector<std::string> out;
  const RunRecord* c = find_run(runs, "fig6_constrained");
  const RunRecord* u = find_run(runs, "fig6_unconstrained");
  if (c && u) {
    out.push_back(fmt::format(
        "Figure 6: with α + pβ = 1 the largest stretch is {:.2f}% (largest |strain| {:.2f}%, mean "
        "{:.3f}%); without the constraint it is {:.2f}% (|strain| {:.2f}%, mean {:.3f}%): {}.",
        100 * c->report.measures.max_stretch, 100 * c->report.measures.max_strain,
        100 * c->report.measures.mean_strain, 100 * u->report.measures.max_stretch,
        100 * u->report.measures.max_strain, 100 * u->report.measures.mean_strain,
        u->report.measures.max_stretch > c->report.measures.max_stretch
            ? "the unconstrained mix over-stretches"
            : "the unconstrained mix does NOT stretch more here"));
  }
  // The swaps and the drape mixes: how close to cloth they are (stretch against the inputs' own,
  // the lowest point against the ground) and to what they mix.
  const auto mix_finding = [&](const std::string& id, const std::string& what) {
    const RunRecord* r = find_run(runs, id);
    if (!r || r->result.synthesis.motions.empty()) return;
    const ReportMeasures& m = r->report.measures;
    std::string inputs;
    std::string rms;
    double input_stretch = 0;
    double input_height = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < r->recipe.motions.size(); ++k) {
      const std::string& name = r->recipe.motions[k].name;
      if (k < r->result.input_measures.size()) {
        const auto& im = r->result.input_measures[k];
        inputs +=
            fmt::format("{}{} {:.2f}%", inputs.empty() ? "" : ", ", name, 100 * im.max_stretch);
        input_stretch = std::max(input_stretch, im.max_stretch);
        input_height = std::min(input_height, im.min_height);
      }
      if (const auto* d = difference_to(r->report, name)) {
        rms += fmt::format("{}{} {:.1f} mm", rms.empty() ? "" : ", ", name, d->rms_mm);
      }
    }
    const double below = -std::min(m.min_height, 0.0);
    // Within half a millimetre it is on the ground (a mix of two drapes lying on it ends a
    // fraction of a millimetre either side: float32 caches, truncated decomposition); within a
    // centimetre the height gets a decimal.
    const double height_mm = 1000 * std::abs(m.min_height);
    const std::string lowest = height_mm < 0.5
                                   ? std::string("on the ground")
                                   : fmt::format("{} mm {} the ground",
                                                 height_mm < 10 ? fmt::format("{:.1f}", height_mm)
                                                                : fmt::format("{:.0f}", height_mm),
                                                 m.min_height >= 0 ? "above" : "BELOW");
    out.push_back(fmt::format(
        "{}: largest stretch {:.2f}% (the inputs: {}), compression {:.1f}%, lowest point {}{}; "
        "RMS to {}. {}",
        what, 100 * m.max_stretch, inputs, 100 * m.max_compression, lowest,
        below > 0.001 ? fmt::format(" (the mix PENETRATES the ground by {:.0f} mm)", 1000 * below)
                      : "",
        rms,
        m.max_stretch <= input_stretch + 0.005 && m.min_height >= input_height - 0.001
            ? "It stretches no more than the simulations themselves and stays above the ground."
            : "It is NOT cloth: it over-stretches or goes below the ground where the simulations "
              "do not (a partial mix of two different motions; docs/demo.md)."));
  };
  mix_finding("swap",
              "Swap of all components, flag ← breeze (truncated decomposition, the residual "
              "follows the weights)");
  mix_finding("swap_per_frame", "Swap of the dominant components per frame, flag ← breeze");
  mix_finding("drape_mix", "Drape mix, 0.7 cotton + 0.3 silk over all components");
  mix_finding("drape_swap", "Drape swap per frame (p = 0.9), cotton ← silk");
  for (const ReportThreshold& t : threshold_comparisons(runs)) {
    const ReportSelection* sa = first_selection(runs, t.low);
    const ReportSelection* sb = first_selection(runs, t.high);
    out.push_back(fmt::format(
        "Per-{} selection: p = {:.2g} mixes {:.1f} of {} components on average, p = {:.2g} mixes "
        "{:.1f}; the two results differ by {:.1f} mm RMS per vertex, while each differs from the "
        "{} by {:.1f} / {:.1f} mm: the threshold changes {:.0f}% of the edit's effect{}.",
        t.selection == "per_frame" ? "frame" : "interval", t.p_low, sa->mean(), sa->component_count,
        t.p_high, sb->mean(), t.between_mm, find_run(runs, t.low)->report.target,
        t.low_to_target_mm, t.high_to_target_mm, 100 * t.ratio,
        t.ratio < 0.5 ? " (the paper: results within 70–95 % barely differ)"
                      : " — NOT the paper's \"barely differ\""));
  }
  if (const RunRecord* f5 = find_run(runs, "fig5")) {
    const auto& rep = f5->result.decomposition->model.report;
    out.push_back(fmt::format(
        "ICA of the flag and the wave (used by every flag + wave recipe, decomposed once): {} "
        "components, {:.2f}% of the variance, FastICA {} after {} iterations (last change {:.2g}).",
        rep.components, 100 * rep.explained_variance,
        rep.converged ? "converged" : "did NOT converge", rep.iterations, rep.final_change));
  }
  std::set<const synth::Decomposition*> seen;
  for (const auto& run : runs) {
    const synth::Decomposition* d = run.result.decomposition.get();
    if (!d || !seen.insert(d).second) continue;
    for (const auto& n : d->notes)
      out.push_back(fmt::format("Decomposition of {}: {}.", run.item.id, n));
    for (const auto& w : d->warnings)
      out.push_back(fmt::format("Decomposition of {}: WARNING: {}.", run.item.id, w));
  }
  if (const RunRecord* id = find_run(runs, "identity")) {
    if (const auto* d = difference_to(id->report, id->report.target)) {
      out.push_back(
          fmt::format("Identity: α = 1, β = 0 reproduces the {} to {:.2g} mm RMS per vertex.",
                      d->motion, d->rms_mm));
    }
  }
  return out;
}

}  // namespace

DemoSummary run_demo(const DemoOptions& options) {
  const auto t_start = Clock::now();
  if (options.output_dir.empty()) throw UsageError("the demo needs an output directory (-o DIR)");
  const fs::path out = fs::absolute(options.output_dir).lexically_normal();
  check_output_dir(out);
  const std::string recipes_dir = options.recipes_dir.empty()
                                      ? find_demo_dir("examples/demo", options.source_dir)
                                      : options.recipes_dir;
  const std::string scenes_dir =
      options.scenes_dir.empty() ? find_demo_dir("scenes", options.source_dir) : options.scenes_dir;
  if (!fs::is_directory(scenes_dir)) {
    throw UsageError(fmt::format("scenes directory '{}' does not exist", scenes_dir));
  }

  RecipeOverrides overrides;
  if (options.quick) {
    overrides.scene_frames = options.quick_frames;
    overrides.scene_resolution = options.quick_resolution;
  }

  // Load (and so check) every recipe before any simulation: a typo fails in milliseconds.
  const auto items = demo_items();
  std::vector<RunRecord> runs;
  for (const auto& item : items) {
    const fs::path path = fs::path(recipes_dir) / (item.id + ".toml");
    if (!fs::exists(path)) {
      throw IoError(path.string(), "demo recipe not found (is the recipes directory complete?)");
    }
    RunRecord run{.item = item, .recipe = load_recipe(path.string(), overrides)};
    for (auto& m : run.recipe.motions) {
      if (m.kind == MotionSpec::Kind::Scene) {
        // The scenes directory first (by file name); a demo-only scene shipped beside the recipe
        // (e.g. examples/demo/flag_breeze.toml) is used as the recipe names it.
        const std::string shipped = (fs::path(scenes_dir) / fs::path(m.scene).filename()).string();
        if (fs::exists(shipped) || !fs::exists(m.scene)) m.scene = shipped;
        if (!fs::exists(m.scene)) {
          throw IoError(m.scene, fmt::format("scene of motion '{}' in recipe '{}' not found",
                                             m.name, path.string()));
        }
      }
    }
    runs.push_back(std::move(run));
  }

  WorkDir work(out);
  const fs::path& root = work.path();
  DemoSummary summary;
  DemoReport& report = summary.report;
  report.version = kVersion;
  report.command = options.command;
  report.quick = options.quick;

  MotionCache cache;
  DecompositionCache decompositions;  // recipes over the same motions and options decompose once
  std::map<std::string, std::size_t> input_index;  // name → report.inputs
  for (std::size_t r = 0; r < runs.size(); ++r) {
    RunRecord& run = runs[r];
    report_progress(options.progress,
                    {"demo", static_cast<double>(r) / static_cast<double>(runs.size()),
                     fmt::format("{}/{} {}", r + 1, runs.size(), run.item.id)});
    RunOptions ro;
    ro.progress = tagged(options.progress, run.item.id);
    ro.cache = &cache;
    ro.decompositions = &decompositions;
    ro.write_outputs = false;

    // Resolve first (timed) so that simulation time is reported per input motion.
    const std::size_t before = cache.size();
    const auto t_resolve = Clock::now();
    const auto motions = resolve_motions(run.recipe, ro);
    const double resolve_seconds = seconds_since(t_resolve);
    const std::size_t added = cache.size() - before;

    const auto t_run = Clock::now();
    run.result = run_recipe(run.recipe, ro);
    const auto& d = *run.result.decomposition;

    for (std::size_t k = 0; k < run.recipe.motions.size(); ++k) {
      const auto& spec = run.recipe.motions[k];
      if (input_index.count(spec.name)) continue;
      const auto& m = d.motions[k];
      ReportInput in;
      in.name = spec.name;
      switch (spec.kind) {
        case MotionSpec::Kind::Scene: {
          std::error_code ec;
          const bool shipped = fs::equivalent(fs::path(spec.scene).parent_path(), scenes_dir, ec);
          in.origin =
              (shipped ? "scenes/" : "examples/demo/") + fs::path(spec.scene).filename().string();
        } break;
        case MotionSpec::Kind::Generator:
          in.origin = fmt::format("generated {} on the mesh of {}",
                                  synth::to_string(spec.generate.kind), spec.mesh_of);
          break;
        case MotionSpec::Kind::Cache:
          in.origin = spec.written_cache;
          break;
      }
      in.vertices = m.vertex_count();
      in.frames = m.frame_count();
      in.fps = m.fps;
      if (k < run.result.input_measures.size()) {
        in.measures = to_report(run.result.input_measures[k]);
      }
      in.seconds = added > 0 ? resolve_seconds / static_cast<double>(added) : 0;
      in.files = write_outputs(root, "inputs", spec.name, m);
      input_index[spec.name] = report.inputs.size();
      report.inputs.push_back(in);
    }

    ReportResult& res = run.report;
    res.id = run.item.id;
    res.title = run.item.title;
    res.description = run.recipe.description;
    res.recipe = "examples/demo/" + run.item.id + ".toml";
    res.component_count = d.component_count();
    res.explained_variance = d.model.report.explained_variance;
    const auto& syn = run.result.synthesis;
    if (syn.motions.empty()) {
      throw InputError({.file = run.recipe.file}, "the recipe edits no motion",
                       "at least one [[edits]] entry");
    }
    for (std::size_t e = 0; e < syn.motions.size(); ++e) {
      const int target = syn.edited_motions[e];
      const std::string& target_name = run.recipe.motions[static_cast<std::size_t>(target)].name;
      const std::string stem =
          syn.motions.size() == 1 ? run.item.id : run.item.id + "_" + target_name;
      for (auto& f : write_outputs(root, run.item.id, stem, syn.motions[e])) res.files.push_back(f);
      if (e > 0) continue;  // the report's numbers are those of the first edited motion
      res.target = target_name;
      const auto& m = run.result.measures.at(e);
      res.measures = to_report(m);
      for (std::size_t k = 0; k < m.rms_to_inputs_mm.size() && k < run.recipe.motions.size(); ++k) {
        res.differences.push_back({.motion = run.recipe.motions[k].name,
                                   .rms_mm = m.rms_to_inputs_mm[k],
                                   .frames = k < m.rms_to_inputs_frames.size()
                                                 ? static_cast<long long>(m.rms_to_inputs_frames[k])
                                                 : 0});
      }
    }
    for (std::size_t p = 0; p < syn.plans.size(); ++p) {
      const auto& plan = syn.plans[p];
      const int edit = p < syn.plan_edit.size() ? syn.plan_edit[p] : static_cast<int>(p);
      const auto& spec = run.recipe.edits.at(static_cast<std::size_t>(edit));
      const Eigen::MatrixXd q = syn.selection(p);
      ReportSelection sel;
      sel.mode = synth::to_string(spec.selection.mode);
      sel.p = synth::constraint_p(spec.selection);
      sel.edit = fmt::format("edit {} ({}{})", edit + 1, synth::to_string(spec.mode),
                             p > 0 && syn.plan_edit[p] == syn.plan_edit[p - 1] ? ", mirrored" : "");
      sel.component_count = q.rows();
      sel.first_frame = plan.target_frames.begin;
      for (Index j = 0; j < q.cols(); ++j) sel.per_frame.push_back(q.col(j).sum());
      res.selections.push_back(sel);
    }
    res.seconds = resolve_seconds + seconds_since(t_run);
    report.results.push_back(res);
  }

  report_progress(options.progress, {"demo", 0.95, "plots and report"});
  fs::create_directories(root / "plots");
  auto add_plot = [&](const std::string& file, const std::string& title, const std::string& caption,
                      const std::string& svg) {
    write_svg((root / file).string(), svg);
    report.plots.push_back({title, file, caption});
  };
  if (const RunRecord* fig5 = find_run(runs, "fig5")) {
    add_plot("plots/components.svg", "Leading independent components",
             "The leading independent components (the rows of s with the largest variance) over "
             "the concatenated timeline of the flag and the designer motion. Dashed lines mark "
             "where each motion starts (its first column is zeroed in the velocity domain); the "
             "yellow band is the edited target range and the green band the source range.",
             render_svg(components_plot(*fig5, 4)));
  }
  const LinePlot sel = selection_plot(runs);
  if (!sel.panels.empty()) {
    add_plot("plots/selection.svg", "Components selected per frame",
             "How many components the threshold selected at each edited frame: per frame (6)–(8) "
             "the count changes from frame to frame; per interval (9) it is constant over each "
             "interval. p = 0.95 selects more than p = 0.7.",
             render_svg(sel));
  }
  const LinePlot strain = strain_plot(runs);
  if (!strain.panels.empty()) {
    add_plot("plots/strain_fig6.svg", "Figure 6: strain per frame",
             "The largest edge strain at each frame: the flag as simulated, the mix with "
             "α + pβ = 1, and the same mix without the constraint (over-stretched).",
             render_svg(strain));
  }
  add_plot("plots/strain.svg", "Edge strain of every motion",
           "Max, 99th-percentile and mean edge strain of the inputs and of each result.",
           render_svg(strain_bars(report)));

  report.findings = findings(runs);
  report.thresholds = threshold_comparisons(runs);
  report.seconds = seconds_since(t_start);
  write_report(root.string(), report);

  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file()) {
      summary.files.push_back(fs::relative(entry.path(), root).generic_string());
    }
  }
  std::sort(summary.files.begin(), summary.files.end());
  move_into_place(work, out);
  report_progress(options.progress, {"demo", 1.0, "done"});
  return summary;
}

}  // namespace clothmix::app
