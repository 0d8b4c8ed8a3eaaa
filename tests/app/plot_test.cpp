#include "clothmix/app/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <string>

#include "clothmix/core/error.hpp"

namespace clothmix::app {
namespace {

std::size_t count(const std::string& haystack, const std::string& needle) {
  std::size_t n = 0;
  for (auto pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + needle.size())) {
    ++n;
  }
  return n;
}

// The points="" attribute of every polyline, parsed into (x, y) pairs.
std::vector<std::vector<std::pair<double, double>>> polyline_points(const std::string& svg) {
  std::vector<std::vector<std::pair<double, double>>> lines;
  const std::regex re("<polyline[^>]*points=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator();
       ++it) {
    std::vector<std::pair<double, double>> pts;
    std::istringstream in((*it)[1].str());
    std::string pair;
    while (in >> pair) {
      const auto comma = pair.find(',');
      pts.emplace_back(std::stod(pair.substr(0, comma)), std::stod(pair.substr(comma + 1)));
    }
    lines.push_back(pts);
  }
  return lines;
}

// Every element opened is closed: a cheap well-formedness check of the generated SVG.
void expect_balanced(const std::string& svg) {
  EXPECT_EQ(svg.rfind("<svg ", 0), 0u);
  EXPECT_EQ(count(svg, "<svg "), count(svg, "</svg>"));
  EXPECT_EQ(count(svg, "<text "), count(svg, "</text>"));
  EXPECT_EQ(count(svg, "<clipPath "), count(svg, "</clipPath>"));
  EXPECT_EQ(count(svg, "<"), count(svg, ">"));
}

TEST(NiceTicks, CoverTheRangeWithRoundSteps) {
  const auto t = nice_ticks(0.13, 9.7, 5);
  ASSERT_GE(t.size(), 2u);
  EXPECT_LE(t.front(), 0.13);
  EXPECT_GE(t.back(), 9.7);
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  EXPECT_DOUBLE_EQ(t[1] - t[0], 2.0);
  EXPECT_LE(t.size(), 7u);
}

TEST(NiceTicks, NegativeAndSmallRanges) {
  const auto t = nice_ticks(-0.0031, 0.0042, 4);
  EXPECT_LE(t.front(), -0.0031);
  EXPECT_GE(t.back(), 0.0042);
  EXPECT_NEAR(t[1] - t[0], 0.002, 1e-15);
  bool has_zero = false;
  for (const double v : t) has_zero |= v == 0.0;  // exactly zero, never -1e-19
  EXPECT_TRUE(has_zero);
}

TEST(NiceTicks, ZeroWidthRangeIsWidened) {
  const auto t = nice_ticks(3.0, 3.0, 5);
  ASSERT_GE(t.size(), 2u);
  EXPECT_LT(t.front(), 3.0);
  EXPECT_GT(t.back(), 3.0);
  const auto z = nice_ticks(0.0, 0.0, 5);
  EXPECT_LT(z.front(), 0.0);
  EXPECT_GT(z.back(), 0.0);
}

TEST(FormatTick, IsCompact) {
  EXPECT_EQ(format_tick(0.0), "0");
  EXPECT_EQ(format_tick(0.25), "0.25");
  EXPECT_EQ(format_tick(2000.0), "2000");
  EXPECT_EQ(format_tick(-1.5), "-1.5");
  EXPECT_EQ(format_tick(1.5e-5), "1.5e-05");
}

TEST(XmlEscape, EscapesMarkup) {
  EXPECT_EQ(xml_escape("a<b & \"c\" > 'd'"), "a&lt;b &amp; &quot;c&quot; &gt; &apos;d&apos;");
}

TEST(LinePlot, MapsDataToPixelsInsideThePanel) {
  LinePlot plot;
  plot.title = "t";
  plot.width = 600;
  plot.panel_height = 200;
  plot.panels.push_back({.y_label = "y", .series = {{.label = "s", .y = {0, 1, 2, 3, 4}}}});
  const std::string svg = render_svg(plot);
  expect_balanced(svg);
  const auto lines = polyline_points(svg);
  ASSERT_EQ(lines.size(), 1u);
  ASSERT_EQ(lines[0].size(), 5u);
  // x increases evenly, y decreases (SVG y points down) evenly, first at the left edge.
  const double dx = lines[0][1].first - lines[0][0].first;
  EXPECT_GT(dx, 0);
  for (std::size_t i = 1; i < 5; ++i) {
    EXPECT_NEAR(lines[0][i].first - lines[0][i - 1].first, dx, 0.11);
    EXPECT_LT(lines[0][i].second, lines[0][i - 1].second);
  }
  // The whole x range spans the plot width (left margin to right margin).
  EXPECT_NEAR(lines[0][4].first - lines[0][0].first, 600 - 78 - 24, 0.11);
}

TEST(LinePlot, NonFiniteValuesBreakTheLine) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LinePlot plot;
  plot.panels.push_back({.series = {{.y = {1, 2, nan, 3, 4, 5}}}});
  const auto lines = polyline_points(render_svg(plot));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].size(), 2u);
  EXPECT_EQ(lines[1].size(), 3u);
}

TEST(LinePlot, StepSeriesHoldsEachValue) {
  LinePlot plot;
  plot.panels.push_back({.series = {{.x = {10, 11, 12}, .y = {1, 3, 2}, .step = true}}});
  const auto lines = polyline_points(render_svg(plot));
  ASSERT_EQ(lines.size(), 1u);
  ASSERT_EQ(lines[0].size(), 6u);
  EXPECT_DOUBLE_EQ(lines[0][0].second, lines[0][1].second);  // horizontal run at y = 1
  EXPECT_DOUBLE_EQ(lines[0][1].first, lines[0][2].first);    // vertical jump at x = 11
}

TEST(LinePlot, PanelsMarkersSpansAndLegendAppear) {
  LinePlot plot;
  plot.title = "Components <flag & wave>";
  plot.x_label = "frame";
  plot.panels.push_back({.y_label = "s1", .series = {{.label = "IC 1", .y = {0, 1, 0}}}});
  plot.panels.push_back({.y_label = "s2", .series = {{.label = "IC 2", .y = {1, 0, 1}}}});
  plot.markers.push_back({.x = 1, .label = "wave"});
  plot.spans.push_back({.x0 = 0.5, .x1 = 1.5, .label = "edited"});
  const std::string svg = render_svg(plot);
  expect_balanced(svg);
  EXPECT_EQ(count(svg, "<polyline "), 2u);
  EXPECT_EQ(count(svg, "stroke-dasharray"), 1u);  // the marker
  EXPECT_NE(svg.find("Components &lt;flag &amp; wave&gt;"), std::string::npos);
  EXPECT_NE(svg.find(">IC 1<"), std::string::npos);
  EXPECT_NE(svg.find(">IC 2<"), std::string::npos);
  EXPECT_NE(svg.find(">edited<"), std::string::npos);
  EXPECT_NE(svg.find(">frame<"), std::string::npos);
  // Two panels stack: the SVG is taller than one panel plus margins.
  LinePlot one = plot;
  one.panels.pop_back();
  const std::regex h("height=\"([0-9.]+)\"");
  std::smatch m1, m2;
  const std::string svg1 = render_svg(one);
  ASSERT_TRUE(std::regex_search(svg, m2, h));
  ASSERT_TRUE(std::regex_search(svg1, m1, h));
  EXPECT_GT(std::stod(m2[1]), std::stod(m1[1]) + plot.panel_height);
}

TEST(LinePlot, RejectsBadInput) {
  LinePlot empty;
  EXPECT_THROW(render_svg(empty), UsageError);
  LinePlot bad;
  bad.panels.push_back({.series = {{.label = "s", .x = {0, 1}, .y = {1, 2, 3}}}});
  EXPECT_THROW(render_svg(bad), UsageError);
}

TEST(BarChart, BarHeightsAreProportional) {
  BarChart chart;
  chart.title = "strain";
  chart.categories = {"a", "b"};
  chart.series = {"max"};
  chart.values = {{1.0, 2.0}};
  const std::string svg = render_svg(chart);
  expect_balanced(svg);
  const std::regex bar(
      "<rect x=\"[0-9.]+\" y=\"([0-9.]+)\" width=\"[0-9.]+\" height=\"([0-9.]+)\" "
      "fill=\"#[0-9a-f]+\"><title>");
  std::vector<double> heights;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), bar); it != std::sregex_iterator();
       ++it) {
    heights.push_back(std::stod((*it)[2].str()));
  }
  ASSERT_EQ(heights.size(), 2u);
  EXPECT_NEAR(heights[1] / heights[0], 2.0, 0.01);
}

TEST(BarChart, RejectsMismatchedValues) {
  BarChart chart;
  chart.categories = {"a", "b"};
  chart.series = {"x"};
  chart.values = {{1.0}};
  EXPECT_THROW(render_svg(chart), UsageError);
  chart.values = {};
  EXPECT_THROW(render_svg(chart), UsageError);
}

TEST(WriteSvg, WritesTheFile) {
  const auto dir = std::filesystem::temp_directory_path() / "clothmix_plot_test";
  std::filesystem::create_directories(dir);
  const auto path = (dir / "p.svg").string();
  write_svg(path, "<svg></svg>\n");
  std::ifstream in(path);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(s, "<svg></svg>\n");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace clothmix::app
