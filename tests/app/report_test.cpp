#include "clothmix/app/report.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace clothmix::app {
namespace {

DemoReport sample_report() {
  DemoReport r;
  r.version = "0.1.0";
  r.command = "clothmix demo --quick -o out";
  r.quick = true;
  r.seconds = 12.5;
  r.findings = {"constrained is less stretched"};
  r.inputs.push_back({.name = "flag",
                      .origin = "scenes/flag.toml",
                      .vertices = 256,
                      .frames = 48,
                      .fps = 24,
                      .measures = {.max_strain = 0.0312, .mean_strain = 0.004, .min_height = 0.25},
                      .seconds = 1.5,
                      .files = {"inputs/flag.pc2"}});
  ReportResult res;
  res.id = "fig5";
  res.title = "Figure 5 | flutter + wave";
  res.recipe = "examples/demo/fig5.toml";
  res.target = "flag";
  res.measures = {.max_strain = 0.05,
                  .mean_strain = 0.006,
                  .p99_strain = 0.02,
                  .min_height = 0.2,
                  .max_stretch = 0.03,
                  .max_compression = 0.05};
  res.differences = {
      {.motion = "flag", .rms_mm = 12.25, .frames = 48},
      {.motion = "wave", .rms_mm = std::numeric_limits<double>::quiet_NaN(), .frames = 0}};
  res.selections.push_back({.edit = "edit 1",
                            .mode = "per_frame",
                            .p = 0.7,
                            .component_count = 10,
                            .first_frame = 4,
                            .per_frame = {2, 3, 4}});
  res.component_count = 10;
  res.explained_variance = 0.999;
  res.files = {"fig5/fig5.pc2", "fig5/fig5.glb"};
  r.results.push_back(res);
  r.plots.push_back({.title = "Components", .file = "plots/components.svg", .caption = "look"});
  return r;
}

TEST(ReportSelection, SummarisesPerFrameCounts) {
  ReportSelection s{.per_frame = {2, 5, 3, 2}};
  EXPECT_DOUBLE_EQ(s.mean(), 3.0);
  EXPECT_DOUBLE_EQ(s.min(), 2.0);
  EXPECT_DOUBLE_EQ(s.max(), 5.0);
  ReportSelection empty;
  EXPECT_DOUBLE_EQ(empty.mean(), 0.0);
  EXPECT_DOUBLE_EQ(empty.max(), 0.0);
}

TEST(ReportJson, CarriesTheNumbersInSiUnits) {
  const auto j = nlohmann::json::parse(report_json(sample_report()));
  EXPECT_EQ(j["quick"], true);
  EXPECT_DOUBLE_EQ(j["seconds"].get<double>(), 12.5);
  ASSERT_EQ(j["inputs"].size(), 1u);
  EXPECT_EQ(j["inputs"][0]["name"], "flag");
  EXPECT_EQ(j["inputs"][0]["vertices"], 256);
  EXPECT_DOUBLE_EQ(j["inputs"][0]["measures"]["max_strain"].get<double>(), 0.0312);
  const auto& res = j["results"][0];
  EXPECT_EQ(res["id"], "fig5");
  EXPECT_DOUBLE_EQ(res["measures"]["min_height_m"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(res["measures"]["max_stretch"].get<double>(), 0.03);
  EXPECT_DOUBLE_EQ(res["measures"]["max_compression"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(res["differences"][0]["rms_mm"].get<double>(), 12.25);
  EXPECT_TRUE(res["differences"][1]["rms_mm"].is_null());  // NaN is not JSON
  EXPECT_DOUBLE_EQ(res["selections"][0]["mean"].get<double>(), 3.0);
  EXPECT_EQ(res["selections"][0]["per_frame"].size(), 3u);
  EXPECT_EQ(res["files"][1], "fig5/fig5.glb");
  EXPECT_EQ(j["plots"][0]["file"], "plots/components.svg");
}

TEST(ReportMarkdown, TablesUsePercentAndMillimetres) {
  const std::string md = report_markdown(sample_report());
  EXPECT_NE(md.find("# clothmix demo"), std::string::npos);
  EXPECT_NE(md.find("`clothmix demo --quick -o out`"), std::string::npos);
  EXPECT_NE(md.find("| flag | scenes/flag.toml | 256 | 48 | 24 | 3.12 | 0.40 | 250.0 |"),
            std::string::npos);
  // The result row: strain, stretch and compression in %, height in mm, differences per input,
  // selection summary.
  EXPECT_NE(md.find("| [fig5](#fig5) | 5.00 | 3.00 | 5.00 | 0.60 | 200.0 | flag 12.2; wave – | "
                    "per_frame p = 0.7: 3.0 of 10 (min 2, max 4) |"),
            std::string::npos)
      << md;
  // A '|' in a title cannot break the table; it is fine in a heading.
  EXPECT_NE(md.find("### fig5: Figure 5 | flutter + wave"), std::string::npos);
  EXPECT_NE(md.find("[fig5.glb](fig5/fig5.glb)"), std::string::npos);
  EXPECT_NE(md.find("![Components](plots/components.svg)"), std::string::npos);
  EXPECT_NE(md.find("- constrained is less stretched"), std::string::npos);
  EXPECT_NE(md.find("clothmix blend examples/demo/fig5.toml"), std::string::npos);
}

TEST(WriteReport, WritesBothFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "clothmix_report_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  write_report(dir.string(), sample_report());
  EXPECT_TRUE(std::filesystem::exists(dir / "report.md"));
  std::ifstream in(dir / "report.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["results"][0]["id"], "fig5");
  // Nothing else (no temporary files) is left in the directory.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace clothmix::app
