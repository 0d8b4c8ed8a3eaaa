#include "clothmix/app/plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <ostream>

#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"

namespace clothmix::app {

namespace {

// Tableau 10: distinct, colour-blind-friendlier than the SVG named colours.
constexpr std::array<const char*, 10> kPalette = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2",
                                                  "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
                                                  "#9c755f", "#bab0ac"};
constexpr const char* kFont = "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\"";

constexpr double kLeft = 78;  // room for tick labels and the rotated y label
constexpr double kRight = 24;
constexpr double kTitle = 34;  // title line
constexpr double kMarkerLabels = 16;
constexpr double kBottom = 46;  // x tick labels and x label
constexpr double kPanelGap = 14;

std::string num(double v) {
  std::string s = fmt::format("{:.1f}", v);
  if (s == "-0.0") s = "0.0";
  return s;
}

// Maps [d0, d1] onto [p0, p1]; a zero-width domain maps to the middle.
struct Scale {
  double d0, d1, p0, p1;
  double operator()(double v) const {
    if (d1 == d0) return 0.5 * (p0 + p1);
    return p0 + (v - d0) / (d1 - d0) * (p1 - p0);
  }
};

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

double series_x(const PlotSeries& s, std::size_t i) {
  return s.x.empty() ? static_cast<double>(i) : s.x[i];
}

void check_series(const PlotSeries& s) {
  if (!s.x.empty() && s.x.size() != s.y.size()) {
    throw UsageError(fmt::format("plot series '{}' has {} x values for {} y values", s.label,
                                 s.x.size(), s.y.size()));
  }
}

void svg_open(std::string& out, double width, double height) {
  out += fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{}\" height=\"{}\" "
      "viewBox=\"0 0 {} {}\">\n",
      num(width), num(height), num(width), num(height));
  out += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>\n",
                     num(width), num(height));
}

void text(std::string& out, double x, double y, const std::string& s, int size,
          const char* anchor = "start", const std::string& extra = {}) {
  out += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"{}\" {} text-anchor=\"{}\"{}>{}</text>\n",
                     num(x), num(y), size, kFont, anchor, extra, xml_escape(s));
}

// Pixel polylines of one series, split at non-finite values.
std::vector<std::string> polylines(const PlotSeries& s, const Scale& sx, const Scale& sy) {
  std::vector<std::string> lines;
  std::string cur;
  std::size_t count = 0;
  auto flush = [&] {
    if (count >= 1 && !cur.empty()) lines.push_back(cur);
    cur.clear();
    count = 0;
  };
  for (std::size_t i = 0; i < s.y.size(); ++i) {
    const double y = s.y[i];
    if (!std::isfinite(y)) {
      flush();
      continue;
    }
    const double x = series_x(s, i);
    if (!cur.empty()) cur += ' ';
    cur += num(sx(x)) + "," + num(sy(y));
    ++count;
    if (s.step) {
      // Hold the value until the next sample (or one unit past the last one).
      const double next = i + 1 < s.y.size() ? series_x(s, i + 1) : x + 1;
      cur += ' ' + num(sx(next)) + "," + num(sy(y));
    }
  }
  flush();
  return lines;
}

// A light tint (22 % on white) of a #rrggbb colour, as an opaque colour: renderers without
// opacity support (ImageMagick's) then show the same picture. Other colour forms pass through.
std::string tint(const std::string& c) {
  if (c.size() != 7 || c[0] != '#') return c;
  std::string out = "#";
  for (int k = 0; k < 3; ++k) {
    const int v = std::stoi(c.substr(1 + 2 * k, 2), nullptr, 16);
    out += fmt::format("{:02x}", static_cast<int>(255 - 0.22 * (255 - v) + 0.5));
  }
  return out;
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int max_count) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo <= 1e-12 * std::max(1.0, std::abs(lo))) {
    const double pad = lo == 0 ? 1.0 : 0.5 * std::abs(lo);
    lo -= pad;
    hi += pad;
  }
  max_count = std::max(max_count, 1);
  const double raw = (hi - lo) / max_count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * mag;
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw * (1 - 1e-9)) {
      step = m * mag;
      break;
    }
  }
  const double first = std::floor(lo / step + 1e-9) * step;
  const double last = std::ceil(hi / step - 1e-9) * step;
  std::vector<double> ticks;
  for (int k = 0;; ++k) {
    double t = first + k * step;
    if (std::abs(t) < step * 1e-9) t = 0;  // no "-0" or 1e-17 at zero
    ticks.push_back(t);
    if (t >= last - step * 1e-9) break;
  }
  return ticks;
}

std::string format_tick(double value) {
  if (value == 0 || !std::isfinite(value)) return value == 0 ? "0" : fmt::format("{}", value);
  std::string s = fmt::format("{:.4g}", value);
  return s;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string render_svg(const LinePlot& plot) {
  if (plot.panels.empty()) throw UsageError(fmt::format("plot '{}' has no panels", plot.title));
  Range xr;
  for (const auto& panel : plot.panels) {
    for (const auto& s : panel.series) {
      check_series(s);
      for (std::size_t i = 0; i < s.y.size(); ++i) {
        if (std::isfinite(s.y[i])) xr.add(series_x(s, i));
      }
      if (s.step && !s.y.empty()) xr.add(series_x(s, s.y.size() - 1) + 1);
    }
  }
  for (const auto& m : plot.markers) xr.add(m.x);
  for (const auto& sp : plot.spans) {
    xr.add(sp.x0);
    xr.add(sp.x1);
  }
  if (xr.empty()) xr = {0, 1};
  if (xr.hi == xr.lo) xr.hi = xr.lo + 1;

  const double width = std::max(plot.width, 200);
  const double ph = std::max(plot.panel_height, 40);
  const auto n_panels = static_cast<double>(plot.panels.size());
  const double top = kTitle + kMarkerLabels;
  const double height = top + n_panels * ph + (n_panels - 1) * kPanelGap + kBottom;
  const Scale sx{xr.lo, xr.hi, kLeft, width - kRight};

  std::string out;
  svg_open(out, width, height);
  text(out, width / 2, 22, plot.title, 16, "middle", " font-weight=\"bold\"");

  const double plot_bottom = top + n_panels * ph + (n_panels - 1) * kPanelGap;
  // Shaded spans and markers run through every panel.
  for (const auto& sp : plot.spans) {
    const double a = sx(std::min(sp.x0, sp.x1));
    const double b = sx(std::max(sp.x0, sp.x1));
    out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>\n", num(a),
                       num(top), num(std::max(b - a, 1.0)), num(plot_bottom - top),
                       xml_escape(tint(sp.color)));
    if (!sp.label.empty()) text(out, 0.5 * (a + b), top - 4, sp.label, 11, "middle");
  }

  std::size_t colour = 0;
  for (std::size_t p = 0; p < plot.panels.size(); ++p) {
    const auto& panel = plot.panels[p];
    const double y0 = top + static_cast<double>(p) * (ph + kPanelGap);
    const double y1 = y0 + ph;
    Range yr;
    for (const auto& s : panel.series) {
      for (const double y : s.y) yr.add(y);
    }
    if (panel.y_from_zero) yr.add(0);
    if (yr.empty()) yr = {0, 1};
    const auto yt = nice_ticks(yr.lo, yr.hi, std::max(2, static_cast<int>(ph / 35)));
    const Scale sy{yt.front(), yt.back(), y1, y0};

    out += fmt::format(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999999\"/>\n",
        num(kLeft), num(y0), num(width - kRight - kLeft), num(ph));
    for (const double t : yt) {
      const double y = sy(t);
      out += fmt::format(
          "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#e6e6e6\" "
          "stroke-width=\"1\"/>\n",
          num(kLeft), num(y), num(width - kRight), num(y));
      text(out, kLeft - 6, y + 4, format_tick(t), 11, "end");
    }
    if (!panel.y_label.empty()) {
      const double cy = 0.5 * (y0 + y1);
      text(out, 16, cy, panel.y_label, 12, "middle",
           fmt::format(" transform=\"rotate(-90 16 {})\"", num(cy)));
    }
    double legend_x = width - kRight - 8;
    for (const auto& s : panel.series) {
      const std::string c = s.color.empty() ? kPalette[colour++ % kPalette.size()] : s.color;
      for (const auto& pts : polylines(s, sx, sy)) {
        out += fmt::format(
            "<polyline fill=\"none\" stroke=\"{}\" "
            "stroke-width=\"1.4\" stroke-linejoin=\"round\" points=\"{}\"/>\n",
            xml_escape(c), pts);
      }
      if (!s.label.empty()) {
        // Legend entries right-aligned along the top edge of the panel, last series leftmost.
        const double w = 7.0 * static_cast<double>(s.label.size()) + 26;
        legend_x -= w;
        out += fmt::format(
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"16\" fill=\"#ffffff\" "
            "fill-opacity=\"0.8\"/>\n",
            num(legend_x), num(y0 + 3), num(w));
        out += fmt::format(
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"3\"/>\n",
            num(legend_x + 4), num(y0 + 11), num(legend_x + 20), num(y0 + 11), xml_escape(c));
        text(out, legend_x + 24, y0 + 15, s.label, 11);
      }
    }
  }

  for (const auto& m : plot.markers) {
    const double x = sx(m.x);
    out += fmt::format(
        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"1.2\" "
        "stroke-dasharray=\"5,3\"/>\n",
        num(x), num(top), num(x), num(plot_bottom), xml_escape(m.color));
    if (!m.label.empty()) text(out, x + 3, top + 11, m.label, 11, "start");
  }

  const auto xt = nice_ticks(xr.lo, xr.hi, std::max(2, static_cast<int>(width / 90)));
  for (const double t : xt) {
    if (t < xr.lo - 1e-9 * (xr.hi - xr.lo) || t > xr.hi + 1e-9 * (xr.hi - xr.lo)) continue;
    const double x = sx(t);
    out += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#999999\"/>\n",
                       num(x), num(plot_bottom), num(x), num(plot_bottom + 5));
    text(out, x, plot_bottom + 18, format_tick(t), 11, "middle");
  }
  if (!plot.x_label.empty())
    text(out, 0.5 * (kLeft + width - kRight), height - 8, plot.x_label, 12, "middle");
  out += "</svg>\n";
  return out;
}

std::string render_svg(const BarChart& chart) {
  if (chart.categories.empty() || chart.series.empty()) {
    throw UsageError(fmt::format("bar chart '{}' has no categories or no series", chart.title));
  }
  if (chart.values.size() != chart.series.size()) {
    throw UsageError(fmt::format("bar chart '{}' has {} value rows for {} series", chart.title,
                                 chart.values.size(), chart.series.size()));
  }
  Range yr;
  yr.add(0);
  for (std::size_t s = 0; s < chart.values.size(); ++s) {
    if (chart.values[s].size() != chart.categories.size()) {
      throw UsageError(fmt::format("bar chart '{}': series '{}' has {} values for {} categories",
                                   chart.title, chart.series[s], chart.values[s].size(),
                                   chart.categories.size()));
    }
    for (const double v : chart.values[s]) yr.add(v);
  }
  for (const double r : chart.reference_lines) yr.add(r);

  const double width = std::max(chart.width, 200);
  const double height = std::max(chart.height, 120);
  const double top = kTitle + 22;               // title + legend row
  const double bottom = height - kBottom - 14;  // category labels may take two lines
  const auto yt = nice_ticks(yr.lo, yr.hi, 5);
  const Scale sy{yt.front(), yt.back(), bottom, top};

  std::string out;
  svg_open(out, width, height);
  text(out, width / 2, 22, chart.title, 16, "middle", " font-weight=\"bold\"");
  for (const double t : yt) {
    const double y = sy(t);
    out += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#e6e6e6\"/>\n",
                       num(kLeft), num(y), num(width - kRight), num(y));
    text(out, kLeft - 6, y + 4, format_tick(t), 11, "end");
  }
  if (!chart.y_label.empty()) {
    const double cy = 0.5 * (top + bottom);
    text(out, 16, cy, chart.y_label, 12, "middle",
         fmt::format(" transform=\"rotate(-90 16 {})\"", num(cy)));
  }

  const auto n_cat = static_cast<double>(chart.categories.size());
  const auto n_ser = static_cast<double>(chart.series.size());
  const double group = (width - kRight - kLeft) / n_cat;
  const double bar = 0.8 * group / n_ser;
  for (std::size_t c = 0; c < chart.categories.size(); ++c) {
    const double gx = kLeft + static_cast<double>(c) * group + 0.1 * group;
    for (std::size_t s = 0; s < chart.series.size(); ++s) {
      const double v = chart.values[s][c];
      if (!std::isfinite(v)) continue;
      const double x = gx + static_cast<double>(s) * bar;
      const double ya = sy(std::max(v, 0.0));
      const double yb = sy(std::min(v, 0.0));
      out += fmt::format(
          "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" "
          "fill=\"{}\"><title>{}</title></rect>\n",
          num(x), num(ya), num(std::max(bar - 2, 1.0)), num(std::max(yb - ya, 0.5)),
          kPalette[s % kPalette.size()],
          xml_escape(chart.series[s] + ", " + chart.categories[c] + ": " + format_tick(v)));
      text(out, x + 0.5 * bar, ya - 3, format_tick(v), 10, "middle");
    }
    text(out, kLeft + (static_cast<double>(c) + 0.5) * group, bottom + 16, chart.categories[c], 11,
         "middle");
  }
  out += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#333333\"/>\n",
                     num(kLeft), num(sy(0)), num(width - kRight), num(sy(0)));
  for (const double r : chart.reference_lines) {
    out += fmt::format(
        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#c03030\" "
        "stroke-dasharray=\"6,4\"/>\n",
        num(kLeft), num(sy(r)), num(width - kRight), num(sy(r)));
  }
  double lx = kLeft;
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{}\"/>\n",
                       num(lx), num(kTitle + 2), kPalette[s % kPalette.size()]);
    text(out, lx + 16, kTitle + 12, chart.series[s], 11);
    lx += 7.0 * static_cast<double>(chart.series[s].size()) + 36;
  }
  out += "</svg>\n";
  return out;
}

void write_svg(const std::string& path, const std::string& svg) {
  io::atomic_write(path, [&](std::ostream& os) { os << svg; });
}

}  // namespace clothmix::app
