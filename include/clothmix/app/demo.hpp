#pragma once
// `clothmix demo`: the paper's results end to end on the shipped scenes (docs/demo.md). It runs the
// recipes in examples/demo/*.toml — the same files `clothmix blend` runs as they are — with one
// shared motion cache, so the flag and its breeze twin are simulated once and the designer motion
// is generated once, then writes every result (PC2 + OBJ, GLB), the plots (SVG) and report.md /
// report.json into one output directory.
#include <string>
#include <vector>

#include "clothmix/app/report.hpp"
#include "clothmix/core/progress.hpp"

namespace clothmix::app {

/// One result of the demo: a recipe and how the report presents it.
struct DemoItem {
  std::string id;     ///< file stem of the recipe and of the outputs, e.g. "fig5"
  std::string title;  ///< heading in the report (the description is the recipe's `description`)
};

/// The demo's results in report order: fig5, fig6_constrained, fig6_unconstrained, swap,
/// select_frame_p70, select_frame_p95, select_interval_p70, select_interval_p95, identity.
/// Each has examples/demo/<id>.toml.
std::vector<DemoItem> demo_items();

struct DemoOptions {
  std::string output_dir = "clothmix-demo";  ///< created; a previous demo output is replaced
  /// Directory holding the demo recipes (<id>.toml); empty = find_demo_dir("examples/demo").
  std::string recipes_dir;
  /// Directory holding the scenes the recipes simulate (flag.toml): each recipe's `scene` is
  /// looked up here by file name first; one not found here is used as the recipe names it (the
  /// demo-only examples/demo/flag_breeze.toml). Empty = find_demo_dir("scenes").
  std::string scenes_dir;
  /// The source tree, last place find_demo_dir looks (the CLI passes CLOTHMIX_SOURCE_DIR).
  std::string source_dir;
  /// Smaller grids and fewer frames (seconds instead of a minute): for tests and a first look.
  bool quick = false;
  int quick_resolution = 12;  ///< grid vertices per side in quick mode
  int quick_frames = 60;      ///< frames per simulated scene in quick mode
  std::string command;        ///< how the demo was invoked, for the report
  ProgressCallback progress;  ///< stages "demo", plus the recipe stages; false cancels
};

/// What the demo produced.
struct DemoSummary {
  DemoReport report;               ///< what report.md / report.json say
  std::vector<std::string> files;  ///< every file written, relative to output_dir
};

/// Runs the demo. Work happens in a temporary directory beside output_dir, renamed to output_dir
/// only when everything succeeded, so a failure leaves no partial output (and an existing
/// output_dir untouched). Throws UsageError when output_dir exists and is neither empty nor a
/// previous demo output (it has report.json), InputError / IoError / SimulationDiverged from the
/// recipes, Cancelled when the progress callback says so.
DemoSummary run_demo(const DemoOptions& options);

/// Finds a shipped data directory `relative` (e.g. "scenes", "examples/demo"): next to the
/// executable's prefix as installed (EXE_DIR/../share/clothmix/RELATIVE), then in the source
/// tree `source_dir` (the build's CLOTHMIX_SOURCE_DIR). `exe_path` may be empty (then
/// /proc/self/exe is used). Returns the first directory that exists; throws UsageError listing
/// the places looked at otherwise.
std::string find_demo_dir(const std::string& relative, const std::string& source_dir,
                          const std::string& exe_path = {});

}  // namespace clothmix::app
