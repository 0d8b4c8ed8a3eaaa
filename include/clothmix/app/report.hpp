#pragma once
// The demo's report: a plain struct of numbers and file names, written as Markdown for people
// (report.md, with the plots linked) and as JSON for tests and pipelines (report.json, the same
// numbers). Nothing here computes: the demo fills the struct (app/demo.hpp).
#include <string>
#include <vector>

namespace clothmix::app {

/// Geometric measures of one motion (METHOD.md §5), as synth::measure_motion computes them.
struct ReportMeasures {
  double max_strain = 0;       ///< largest edge strain |l − l0| / l0 over all edges and frames
  double mean_strain = 0;      ///< mean edge strain
  double p99_strain = 0;       ///< 99th-percentile edge strain
  double min_height = 0;       ///< lowest vertex height above the ground over all frames, metres
  double max_stretch = 0;      ///< largest l / l0 − 1 (stretch only; fig. 6's over-stretch)
  double max_compression = 0;  ///< largest 1 − l / l0 (compression: cloth buckles instead)
};

/// One input motion of the demo (a simulation or a generated designer motion).
struct ReportInput {
  std::string name;    ///< motion name used in the recipes, e.g. "flag"
  std::string origin;  ///< "scenes/flag.toml", "generate wave on flag", …
  long long vertices = 0;
  long long frames = 0;
  double fps = 0;
  ReportMeasures measures;
  double seconds = 0;              ///< time to simulate or generate it
  std::vector<std::string> files;  ///< written files, relative to the report directory
};

/// The RMS per-vertex difference of a result to one input motion.
struct ReportDifference {
  std::string motion;    ///< the input's name
  double rms_mm = 0;     ///< millimetres
  long long frames = 0;  ///< frames compared (the common leading frames)
};

/// How many components one edit mixed, per edited frame (column sums of q).
struct ReportSelection {
  std::string edit;               ///< e.g. "edit 1 (weighted, per_frame p = 0.7)"
  std::string mode;               ///< "all", "per_frame", "per_interval", "components"
  double p = 1;                   ///< threshold (1 for "all")
  long long component_count = 0;  ///< a, the components available
  long long first_frame = 0;      ///< first edited target frame (0-based)
  std::vector<double> per_frame;  ///< selected count at each edited frame
  double mean() const;            ///< mean of per_frame (0 when empty)
  double min() const;             ///< smallest (0 when empty)
  double max() const;             ///< largest (0 when empty)
};

/// One synthesised result (one recipe).
struct ReportResult {
  std::string id;           ///< short name, also the file stem, e.g. "fig5"
  std::string title;        ///< e.g. "Figure 5: natural flutter + artificial wave"
  std::string description;  ///< one or two sentences: what was mixed and how
  std::string recipe;       ///< the recipe file as shipped, e.g. "examples/demo/fig5.toml"
  std::string target;       ///< the edited input motion
  ReportMeasures measures;
  std::vector<ReportDifference> differences;  ///< one per input motion of the recipe
  std::vector<ReportSelection> selections;    ///< one per edit (plan)
  long long component_count = 0;              ///< a of the decomposition used
  double explained_variance = 0;              ///< of that decomposition
  std::vector<std::string> files;             ///< written files, relative to the report directory
  double seconds = 0;                         ///< decomposition (if not cached) + synthesis
};

/// A plot written beside the report.
struct ReportPlot {
  std::string title;
  std::string file;     ///< relative to the report directory
  std::string caption;  ///< what to look at
};

/// The paper's "p in 70–95 % barely matters" (METHOD.md §4.4), measured: two results of the same
/// edit at a low and a high threshold, how far apart they are and how far each is from the target.
struct ReportThreshold {
  std::string selection;  ///< "per_frame" or "per_interval"
  std::string low, high;  ///< result ids, e.g. "select_frame_p70", "select_frame_p95"
  double p_low = 0, p_high = 0;
  double between_mm = 0;  ///< RMS per-vertex distance between the two results
  double low_to_target_mm = 0, high_to_target_mm = 0;  ///< each result's distance to the target
  /// between_mm / mean(low_to_target_mm, high_to_target_mm): how much of the edit's effect the
  /// threshold changes (0 = none; the demo asserts it is well below 1)
  double ratio = 0;
};

/// Everything report.md and report.json contain.
struct DemoReport {
  std::string title = "clothmix demo";
  std::string version;  ///< clothmix version
  std::string command;  ///< how it was produced, e.g. "clothmix demo --quick -o out"
  bool quick = false;
  std::vector<ReportInput> inputs;
  std::vector<ReportResult> results;
  std::vector<ReportPlot> plots;
  std::vector<std::string> findings;        ///< one-line observations, e.g. fig. 6's over-stretch
  std::vector<ReportThreshold> thresholds;  ///< p low vs high, per selection kind
  double seconds = 0;                       ///< total wall time
};

/// report.md: tables of the inputs and results (strain in %, heights and differences in mm),
/// one section per result with its recipe and files, the plots embedded, and the findings.
std::string report_markdown(const DemoReport& report);

/// report.json: the same numbers in SI units (strain as a fraction, heights in metres,
/// differences in mm as named), NaN/Inf as null. Schema in docs/demo.md.
std::string report_json(const DemoReport& report);

/// Writes DIR/report.md and DIR/report.json, each atomically. Throws IoError.
void write_report(const std::string& dir, const DemoReport& report);

}  // namespace clothmix::app
