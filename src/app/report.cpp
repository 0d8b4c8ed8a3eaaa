#include "clothmix/app/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numeric>
#include <ostream>

#include "clothmix/io/atomic_write.hpp"

namespace clothmix::app {

double ReportSelection::mean() const {
  if (per_frame.empty()) return 0;
  return std::accumulate(per_frame.begin(), per_frame.end(), 0.0) /
         static_cast<double>(per_frame.size());
}
double ReportSelection::min() const {
  return per_frame.empty() ? 0 : *std::min_element(per_frame.begin(), per_frame.end());
}
double ReportSelection::max() const {
  return per_frame.empty() ? 0 : *std::max_element(per_frame.begin(), per_frame.end());
}

namespace {

using nlohmann::json;

// A number for JSON: non-finite values become null (JSON has no NaN).
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  std::string s = fmt::format("{:.{}f}", v, digits);
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);  // no "-0.0"
  return s;
}
std::string percent(double fraction) { return fixed(100 * fraction, 2); }
std::string millimetres(double metres) { return fixed(1000 * metres, 1); }

// Markdown table cells must not contain a bare '|' or a newline.
std::string cell(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string links(const std::vector<std::string>& files) {
  std::string out;
  for (const auto& f : files) {
    if (!out.empty()) out += ", ";
    out += fmt::format("[{}]({})", cell(std::filesystem::path(f).filename().string()), f);
  }
  return out;
}

std::string selection_summary(const ReportSelection& s) {
  if (s.per_frame.empty()) return "–";
  const std::string what = s.mode == "all" ? "all" : fmt::format("{} p = {}", s.mode, s.p);
  if (s.min() == s.max()) {
    return fmt::format("{}: {:g} of {}", what, s.min(), s.component_count);
  }
  return fmt::format("{}: {:.1f} of {} (min {:g}, max {:g})", what, s.mean(), s.component_count,
                     s.min(), s.max());
}

std::string differences_summary(const ReportResult& r) {
  std::string out;
  for (const auto& d : r.differences) {
    if (!out.empty()) out += "; ";
    out += fmt::format("{} {}", d.motion, fixed(d.rms_mm, 1));
  }
  return out.empty() ? "–" : out;
}

json measures_json(const ReportMeasures& m) {
  return {{"max_strain", number(m.max_strain)},           {"mean_strain", number(m.mean_strain)},
          {"p99_strain", number(m.p99_strain)},           {"max_stretch", number(m.max_stretch)},
          {"max_compression", number(m.max_compression)}, {"min_height_m", number(m.min_height)}};
}

}  // namespace

std::string report_markdown(const DemoReport& r) {
  std::string md;
  md += fmt::format("# {}\n\n", r.title);
  if (!r.command.empty()) md += fmt::format("Produced by `{}`", r.command);
  if (!r.version.empty()) md += fmt::format(" (clothmix {})", r.version);
  md += fmt::format(" in {:.1f} s{}.\n\n", r.seconds,
                    r.quick ? " — quick mode: reduced resolution and frame counts" : "");
  md +=
      "Strain is the edge strain |l − l0| / l0 against the rest pose over all edges and frames "
      "(stretch: the largest l / l0 − 1, the over-stretch cloth resists; compression: the largest "
      "1 − l / l0, which real cloth takes up by buckling); "
      "the height is the lowest vertex above the ground over all frames; the difference to an "
      "input is the RMS per-vertex distance over the frames both have, in millimetres. "
      "The same numbers are in [report.json](report.json).\n\n";

  if (!r.findings.empty()) {
    md += "## Findings\n\n";
    for (const auto& f : r.findings) md += fmt::format("- {}\n", f);
    md += "\n";
  }

  md += "## Input motions\n\n";
  md +=
      "| motion | from | vertices | frames | fps | max strain % | mean strain % | "
      "min height mm | time s | files |\n";
  md += "|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& in : r.inputs) {
    md += fmt::format("| {} | {} | {} | {} | {:g} | {} | {} | {} | {} | {} |\n", cell(in.name),
                      cell(in.origin), in.vertices, in.frames, in.fps,
                      percent(in.measures.max_strain), percent(in.measures.mean_strain),
                      millimetres(in.measures.min_height), fixed(in.seconds, 2), links(in.files));
  }
  md += "\n";

  md += "## Results\n\n";
  md +=
      "| result | max strain % | max stretch % | max compression % | mean strain % | "
      "min height mm | RMS difference to inputs, mm | components selected |\n";
  md += "|---|---:|---:|---:|---:|---:|---|---|\n";
  for (const auto& res : r.results) {
    std::string sel;
    for (const auto& s : res.selections) {
      if (!sel.empty()) sel += "; ";
      sel += selection_summary(s);
    }
    md += fmt::format("| [{}](#{}) | {} | {} | {} | {} | {} | {} | {} |\n", cell(res.id), res.id,
                      percent(res.measures.max_strain), percent(res.measures.max_stretch),
                      percent(res.measures.max_compression), percent(res.measures.mean_strain),
                      millimetres(res.measures.min_height), cell(differences_summary(res)),
                      cell(sel.empty() ? "–" : sel));
  }
  md += "\n";

  for (const auto& res : r.results) {
    md += fmt::format("<a id=\"{}\"></a>\n\n### {}: {}\n\n", res.id, res.id, res.title);
    if (!res.description.empty()) md += res.description + "\n\n";
    if (!res.recipe.empty()) {
      md += fmt::format("- Recipe: `{}` (run it alone with `clothmix blend {} -o OUT.glb`)\n",
                        res.recipe, res.recipe);
    }
    if (!res.target.empty()) md += fmt::format("- Edited motion: {}\n", res.target);
    md += fmt::format("- Decomposition: {} components, {}% of the variance\n", res.component_count,
                      fixed(100 * res.explained_variance, 2));
    md += fmt::format(
        "- Edge strain: max {}% (stretch {}%, compression {}%), mean {}%, 99th percentile {}%\n",
        percent(res.measures.max_strain), percent(res.measures.max_stretch),
        percent(res.measures.max_compression), percent(res.measures.mean_strain),
        percent(res.measures.p99_strain));
    md += fmt::format("- Lowest point above the ground: {} mm\n",
                      millimetres(res.measures.min_height));
    for (const auto& d : res.differences) {
      md += fmt::format("- RMS per-vertex difference to {}: {} mm (over {} frames)\n", d.motion,
                        fixed(d.rms_mm, 2), d.frames);
    }
    for (const auto& s : res.selections) {
      md += fmt::format("- Components selected by {}: {}\n", s.edit, selection_summary(s));
    }
    if (!res.files.empty()) md += fmt::format("- Files: {}\n", links(res.files));
    md += fmt::format("- Time: {} s\n\n", fixed(res.seconds, 2));
  }

  if (!r.plots.empty()) {
    md += "## Plots\n\n";
    for (const auto& p : r.plots) {
      md += fmt::format("### {}\n\n![{}]({})\n\n", p.title, p.title, p.file);
      if (!p.caption.empty()) md += p.caption + "\n\n";
    }
  }
  return md;
}

std::string report_json(const DemoReport& r) {
  json j;
  j["title"] = r.title;
  j["version"] = r.version;
  j["command"] = r.command;
  j["quick"] = r.quick;
  j["seconds"] = number(r.seconds);
  j["findings"] = r.findings;
  j["thresholds"] = json::array();
  for (const auto& t : r.thresholds) {
    j["thresholds"].push_back({{"selection", t.selection},
                               {"low", t.low},
                               {"high", t.high},
                               {"p_low", number(t.p_low)},
                               {"p_high", number(t.p_high)},
                               {"between_mm", number(t.between_mm)},
                               {"low_to_target_mm", number(t.low_to_target_mm)},
                               {"high_to_target_mm", number(t.high_to_target_mm)},
                               {"ratio", number(t.ratio)}});
  }
  j["inputs"] = json::array();
  for (const auto& in : r.inputs) {
    j["inputs"].push_back({{"name", in.name},
                           {"origin", in.origin},
                           {"vertices", in.vertices},
                           {"frames", in.frames},
                           {"fps", number(in.fps)},
                           {"measures", measures_json(in.measures)},
                           {"seconds", number(in.seconds)},
                           {"files", in.files}});
  }
  j["results"] = json::array();
  for (const auto& res : r.results) {
    json diffs = json::array();
    for (const auto& d : res.differences) {
      diffs.push_back({{"motion", d.motion}, {"rms_mm", number(d.rms_mm)}, {"frames", d.frames}});
    }
    json sels = json::array();
    for (const auto& s : res.selections) {
      json per = json::array();
      for (const double v : s.per_frame) per.push_back(number(v));
      sels.push_back({{"edit", s.edit},
                      {"mode", s.mode},
                      {"p", number(s.p)},
                      {"component_count", s.component_count},
                      {"first_frame", s.first_frame},
                      {"mean", number(s.mean())},
                      {"min", number(s.min())},
                      {"max", number(s.max())},
                      {"per_frame", per}});
    }
    j["results"].push_back({{"id", res.id},
                            {"title", res.title},
                            {"description", res.description},
                            {"recipe", res.recipe},
                            {"target", res.target},
                            {"measures", measures_json(res.measures)},
                            {"differences", diffs},
                            {"selections", sels},
                            {"component_count", res.component_count},
                            {"explained_variance", number(res.explained_variance)},
                            {"files", res.files},
                            {"seconds", number(res.seconds)}});
  }
  j["plots"] = json::array();
  for (const auto& p : r.plots) {
    j["plots"].push_back({{"title", p.title}, {"file", p.file}, {"caption", p.caption}});
  }
  return j.dump(2) + "\n";
}

void write_report(const std::string& dir, const DemoReport& report) {
  const std::string md = report_markdown(report);
  const std::string js = report_json(report);
  const std::filesystem::path d(dir);
  io::atomic_write((d / "report.json").string(), [&](std::ostream& os) { os << js; });
  io::atomic_write((d / "report.md").string(), [&](std::ostream& os) { os << md; });
}

}  // namespace clothmix::app
