#pragma once
// A small SVG plot writer for reports: line plots in stacked panels that share one x axis (with
// vertical markers and shaded x ranges), and grouped bar charts. Output is self-contained SVG 1.1
// text (no scripts, no external fonts), readable in browsers, Markdown viewers and ImageMagick.
#include <string>
#include <vector>

namespace clothmix::app {

/// One line: y over x. When `x` is empty the points are at x = 0, 1, 2, …
/// Non-finite y values break the line (a gap), they are never drawn.
struct PlotSeries {
  std::string label;      ///< legend text; empty = not in the legend
  std::vector<double> x;  ///< empty, or one per y, increasing
  std::vector<double> y;
  std::string color;  ///< any SVG colour; empty = the next colour of the palette
  bool step = false;  ///< draw as a staircase (value held until the next x), for counts
};

/// One panel: a y axis with its own range and any number of series.
struct PlotPanel {
  std::string y_label;
  std::vector<PlotSeries> series;
  bool y_from_zero = false;  ///< include y = 0 in the range (counts, magnitudes)
};

/// A vertical line across every panel at `x`, labelled at the top (e.g. a motion boundary).
struct PlotMarker {
  double x = 0;
  std::string label;
  std::string color = "#555555";
};

/// A shaded x range [x0, x1] across every panel (e.g. an edited frame range).
struct PlotSpan {
  double x0 = 0, x1 = 0;
  std::string label;
  std::string color = "#f4c542";
};

/// Line plot: panels stacked from top to bottom over one shared x axis.
struct LinePlot {
  std::string title;
  std::string x_label;
  std::vector<PlotPanel> panels;
  std::vector<PlotMarker> markers;
  std::vector<PlotSpan> spans;
  int width = 960;         ///< pixels
  int panel_height = 140;  ///< pixels per panel
};

/// Grouped bar chart: one group of bars per category, one bar per series in each group.
struct BarChart {
  std::string title;
  std::string y_label;
  std::vector<std::string> categories;  ///< group labels along x
  std::vector<std::string> series;      ///< bar labels (legend), one colour each
  /// values[s][c]: series s in category c; every row has categories.size() entries.
  std::vector<std::vector<double>> values;
  std::vector<double> reference_lines;  ///< horizontal dashed lines (e.g. a strain limit)
  int width = 960;
  int height = 320;
};

/// Up to `max_count` + 1 "nice" tick values (steps of 1, 2 or 5 × 10^k) covering [lo, hi];
/// the first tick is ≤ lo and the last ≥ hi. A zero-width range is widened around its value.
std::vector<double> nice_ticks(double lo, double hi, int max_count = 6);

/// Formats a tick value compactly: "0", "0.25", "1.5e-05", "2000".
std::string format_tick(double value);

/// Escapes &, <, >, " and ' for SVG/XML text and attributes.
std::string xml_escape(const std::string& text);

/// Renders the plot as SVG text. Throws UsageError when there is nothing to draw (no panel, or
/// a series whose x and y lengths differ).
std::string render_svg(const LinePlot& plot);
std::string render_svg(const BarChart& chart);

/// Writes SVG text to `path` atomically (io::atomic_write). Throws IoError.
void write_svg(const std::string& path, const std::string& svg);

}  // namespace clothmix::app
