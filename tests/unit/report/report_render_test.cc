// report_render: the markdown holds the Table 3.4 tables and the reader's notes; the JSON parses
// back to the Report's values; gnuplot writes every figure (PNG signature, SVG parses as XML).

#include "services/report/report_render.h"

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "services/report/report_core.h"
#include "tests/unit/report/synthetic_voyage.h"

namespace alongside::report {
namespace {

namespace fs = std::filesystem;

Report synthetic_report() {
  Report rep = analyse(test::synthetic_voyage(), ReportOptions{});
  rep.log_path = "voyage.mcap";
  return rep;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("alongside_report_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ReportRender, MarkdownHasTheTablesAndTheLogSection) {
  const std::string md = render_markdown(synthetic_report());
  EXPECT_NE(md.find("# Run report: voyage.mcap"), std::string::npos);
  EXPECT_NE(md.find("## Run 1: vessel 257000002, follower 1"), std::string::npos);
  EXPECT_NE(md.find("## Run 2: vessel 257000002, follower 1"), std::string::npos);
  EXPECT_NE(md.find("Table 3.4"), std::string::npos);
  // approach 1: samples 10, mean |along| 2, max 2, |across| 1, 1, heading 0.1 rad = 5.730 deg.
  EXPECT_NE(md.find("| approach 1 | 10 | 2.0000 | 2.0000 | 1.0000 | 1.0000 | 5.730 | 5.730 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| breakaway 1 | 25.000 | 35.000 | 10.000 |  |"), std::string::npos);
  EXPECT_NE(md.find("| approach 1 | 0.000 | 5.000 | 5.000 | 5.000 |"), std::string::npos);
  EXPECT_NE(md.find("not settled"), std::string::npos);  // run 2
  EXPECT_NE(md.find("| all alongside | 60 | 0.2083 | 0.2500 |"), std::string::npos);
  EXPECT_EQ(md.find("| all breakaway |"), std::string::npos);  // one breakaway only
  EXPECT_NE(md.find("## Log"), std::string::npos);
  EXPECT_NE(md.find("- reader: file /tmp/x.mcap: torn tail at offset 1234"), std::string::npos);
  EXPECT_NE(md.find("setpoint 2 (approach) at t = 22.25 s: not applied"), std::string::npos);
  // The leader's link row: received 89, lost 11, duplicates 1, restarts 0.
  EXPECT_NE(md.find("| 257000001 | leader | 89 | 11 | 1 | 0 | 0.5000 | 4.500 | 2 |"),
            std::string::npos);
}

TEST(ReportRender, MarkdownOfALogWithNoFollowerSaysWhy) {
  record::Voyage v = test::synthetic_voyage();
  v.coordination_statuses.clear();
  const std::string md = render_markdown(analyse(v, ReportOptions{}));
  EXPECT_NE(md.find("**No follower run:** the log has no CoordinationStatus"), std::string::npos);
  EXPECT_NE(md.find("## Link per reporting MMSI"), std::string::npos);
  EXPECT_NE(md.find("## Tracks"), std::string::npos);
}

TEST(ReportRender, JsonParsesBackToTheReport) {
  const Report rep = synthetic_report();
  const nlohmann::json j = nlohmann::json::parse(render_json(rep));
  EXPECT_EQ(j.at("log"), "voyage.mcap");
  EXPECT_EQ(j.at("t0_unix_ns").get<std::int64_t>(), test::kEpochNs);
  ASSERT_EQ(j.at("runs").size(), 2u);
  const nlohmann::json& r1 = j.at("runs").at(0);
  EXPECT_EQ(r1.at("vessel_mmsi"), test::kVessel);
  EXPECT_EQ(r1.at("scheme"), "observer_controller");
  EXPECT_NEAR(r1.at("settling_time_s").get<double>(), 5.0, 1e-9);
  ASSERT_EQ(r1.at("phases").size(), 5u);
  const nlohmann::json& a1 = r1.at("phases").at(0);
  EXPECT_EQ(a1.at("phase"), "approach");
  EXPECT_EQ(a1.at("number"), 1);
  EXPECT_DOUBLE_EQ(a1.at("errors").at("mean_abs_along_m").get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(a1.at("errors").at("max_abs_heading_deg").get<double>(),
                   0.1 * 180.0 / std::numbers::pi);
  EXPECT_NEAR(a1.at("thrust").at("impulse_x_ns").get<double>(), 500.0, 1e-9);
  EXPECT_DOUBLE_EQ(a1.at("saturation").at("share_y").get<double>(), 0.5);
  EXPECT_NEAR(a1.at("modes").at("waiting").at("share").get<double>(), 0.2, 1e-12);
  EXPECT_EQ(r1.at("phases").at(2).at("phase"), "breakaway");
  EXPECT_FALSE(r1.at("phases").at(2).contains("settling_time_s"));
  EXPECT_EQ(r1.at("phases").at(2).at("link").at("lost"), 8);
  EXPECT_EQ(r1.at("whole").at("follower_counters").at("setpoints_applied"), 3);
  EXPECT_EQ(r1.at("by_phase_kind").at("alongside").at("errors").at("samples"), 60);
  EXPECT_NEAR(r1.at("by_phase_kind").at("alongside").at("duration_s").get<double>(), 30.0, 1e-9);
  EXPECT_TRUE(j.at("runs").at(1).at("settling_time_s").is_null());
  EXPECT_TRUE(j.at("no_runs_reason").is_null());
  EXPECT_EQ(j.at("links").at(0).at("lost"), 11);
  EXPECT_EQ(j.at("tracks").size(), 3u);
  EXPECT_EQ(j.at("log_notes").size(), 1u);
  EXPECT_DOUBLE_EQ(j.at("options").at("settle_band_m").get<double>(), 0.5);

  record::Voyage v;
  const nlohmann::json empty = nlohmann::json::parse(render_json(analyse(v, ReportOptions{})));
  EXPECT_TRUE(empty.at("runs").empty());
  EXPECT_TRUE(empty.at("no_runs_reason").is_string());
  EXPECT_TRUE(empty.at("origin").is_null());
}

TEST(ReportRender, PlotsAreWrittenPngAndSvg) {
  const fs::path dir = fresh_dir("plots_both");
  const std::vector<PlotFigure> figs =
      render_plots(synthetic_report(), dir.string(), PlotFormat::kBoth);
  // xy; run 1 errors, thrust, link; run 2 errors, link (no thrust commands in run 2).
  std::vector<std::string> stems;
  for (const PlotFigure& f : figs) stems.push_back(f.stem);
  EXPECT_EQ(stems, (std::vector<std::string>{"xy", "run1_errors", "run1_thrust", "run1_link",
                                             "run2_errors", "run2_link"}));
  EXPECT_TRUE(fs::is_regular_file(dir / "report.gp"));
  for (const PlotFigure& f : figs) {
    ASSERT_EQ(f.files.size(), 2u) << f.stem;
    const std::string png = slurp(f.files[0]);
    ASSERT_GT(png.size(), 8u) << f.files[0];
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << f.files[0];
    tinyxml2::XMLDocument doc;
    ASSERT_EQ(doc.LoadFile(f.files[1].c_str()), tinyxml2::XML_SUCCESS)
        << f.files[1] << ": " << doc.ErrorStr();
    ASSERT_NE(doc.RootElement(), nullptr);
    EXPECT_STREQ(doc.RootElement()->Name(), "svg") << f.files[1];
  }
  // The markdown links the PNGs relative to its own directory.
  const std::string md = render_markdown(synthetic_report(), figs, "plots");
  EXPECT_NE(md.find("](plots/run1_errors.png)"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(render_json(synthetic_report(), figs));
  EXPECT_EQ(j.at("plots").size(), 6u);
}

TEST(ReportRender, SvgOnlyAndNothingToDraw) {
  const fs::path dir = fresh_dir("plots_svg");
  const std::vector<PlotFigure> figs =
      render_plots(synthetic_report(), dir.string(), PlotFormat::kSvg);
  ASSERT_FALSE(figs.empty());
  for (const PlotFigure& f : figs) {
    ASSERT_EQ(f.files.size(), 1u);
    EXPECT_EQ(fs::path(f.files[0]).extension(), ".svg");
    EXPECT_GT(fs::file_size(f.files[0]), 0u);
  }
  EXPECT_FALSE(fs::exists(dir / "xy.png"));
  // No track and no run: no figure, and gnuplot is not run.
  const fs::path none = fresh_dir("plots_none");
  EXPECT_TRUE(
      render_plots(analyse(record::Voyage{}, ReportOptions{}), none.string(), PlotFormat::kBoth)
          .empty());
  EXPECT_FALSE(fs::exists(none / "report.gp"));
}

TEST(ReportRender, UnwritablePlotDirectoryNamesIt) {
  try {
    render_plots(synthetic_report(), "/proc/alongside_report_nope", PlotFormat::kPng);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/alongside_report_nope"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace alongside::report
