// alongside-sim as a user runs it: exit codes, the summary shape, bad input, signals, and the
// batch modes --compare and --study.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "sim_cli_test" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

struct Result {
  int code;
  std::string out, err;
};

Result run_sim(const std::string& name, std::vector<std::string> args) {
  args.insert(args.begin(), ALONGSIDE_SIM_BIN);
  testing::Process p(args, scratch(name));
  const auto code = p.wait(120s);
  EXPECT_TRUE(code.has_value()) << "alongside-sim did not exit within 120 s";
  return {code.value_or(-1), p.stdout_text(), p.stderr_text()};
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The data rows of the first markdown table in `md` (header and separator rows dropped), each
// split into trimmed cells (`\|` inside a cell is an escaped bar, not a separator).
std::vector<std::vector<std::string>> table_rows(const std::string& md) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(md);
  int table_line = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line.front() != '|') {
      if (table_line > 0) break;  // the end of the first table
      continue;
    }
    if (table_line++ < 2) continue;  // header, separator
    std::vector<std::string> cells;
    std::string cell;
    for (size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
        cell += '|';
        ++i;
      } else if (line[i] == '|') {
        const auto b = cell.find_first_not_of(' ');
        const auto e = cell.find_last_not_of(' ');
        cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    rows.push_back(cells);
  }
  return rows;
}

// A cell that holds one finite number and nothing else.
bool is_number(const std::string& cell) {
  if (cell.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  return end == cell.c_str() + cell.size() && std::isfinite(v);
}

size_t count_lines(const fs::path& p) {
  std::ifstream in(p);
  size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

void expect_figure(const fs::path& dir, const std::string& stem) {
  for (const char* ext : {".png", ".svg"}) {
    const fs::path f = dir / (stem + ext);
    EXPECT_TRUE(fs::is_regular_file(f)) << f;
    if (fs::is_regular_file(f)) {
      EXPECT_GT(fs::file_size(f), 1000u) << f;
    }
  }
}

TEST(SimCliTest, DefaultScenarioPrintsTheSummaryShape) {
  const Result r = run_sim("default", {"--summary-json", "-"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scenario"], "t5.1");
  EXPECT_EQ(j["scheme"], "observer_controller");
  EXPECT_EQ(j["feedback"], "state");
  EXPECT_TRUE(j["finite"].get<bool>());
  EXPECT_TRUE(j["settling_time_s"].is_number());
  EXPECT_LT(j["steady_state"]["max_position_error_m"].get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(j["steady_state"]["from_s"].get<double>(), 150.0);
  EXPECT_EQ(j["max_abs_tau_b"].size(), 3u);
}

TEST(SimCliTest, HelpListsEveryOption) {
  const Result r = run_sim("help", {"--help"});
  ASSERT_EQ(r.code, 0);
  for (const char* opt : {"--set", "--csv", "--summary-json", "--steady-from", "--plot",
                          "--log-level", "--list-scenarios", "--print-scenario", "--help-config",
                          "--compare", "--study", "--study-scenarios", "--out"}) {
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
  }
}

TEST(SimCliTest, UnknownFieldNamesFileLineAndField) {
  const fs::path dir = scratch("typo");
  const fs::path file = dir / "typo.pbtxt";
  {
    const Result ex = run_sim("example", {"--print-scenario", "t5.1"});
    ASSERT_EQ(ex.code, 0);
    std::ofstream(file) << "duraton_s: 30\n" << ex.out;
  }
  const Result r = run_sim("typo-run", {file.string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(file.string() + ":1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("duraton_s"), std::string::npos) << r.err;
}

TEST(SimCliTest, OutOfRangeOverrideNamesFieldAndRange) {
  const Result r = run_sim("range", {"t5.1", "--set", "reference.distance_m=-1"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("reference.distance_m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("-1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("allowed"), std::string::npos) << r.err;
}

TEST(SimCliTest, DivergingRunExitsTwoNamingTheSignalAndTime) {
  const Result r = run_sim("nan", {"t5.1", "--set", "control_rate_hz=2", "--set", "plant_rate_hz=2",
                                   "--summary-json", "-"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("non-finite"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at t="), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["finite"].get<bool>());
  EXPECT_TRUE(j["settling_time_s"].is_null());
}

TEST(SimCliTest, CsvHasOneRowPerControlStep) {
  const fs::path dir = scratch("csv");
  const Result r =
      run_sim("csv-run", {"t3.2", "--set", "duration_s=10", "--csv", (dir / "run.csv").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(dir / "run.csv");
  std::string line;
  int rows = -1;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 10 * 100 + 1);
}

TEST(SimCliTest, PlotWritesPngAndSvg) {
  const fs::path dir = scratch("plot");
  const Result r = run_sim("plot-run", {"t5.1", "--set", "duration_s=20", "--plot", dir.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  int png = 0, svg = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".png" && fs::file_size(e.path()) > 1000) ++png;
    if (e.path().extension() == ".svg" && fs::file_size(e.path()) > 1000) ++svg;
  }
  EXPECT_GE(png, 4);
  EXPECT_GE(svg, 4);
}

TEST(SimCliTest, SigtermStopsCleanlyAndKeepsTheOutputs) {
  const fs::path dir = scratch("sigterm");
  testing::Process p({ALONGSIDE_SIM_BIN, "t5.1", "--set", "duration_s=1000000", "--set",
                      "leader.plan[0].sine.duration_s=1000000", "--summary-json",
                      (dir / "summary.json").string(), "--csv", (dir / "run.csv").string()},
                     dir / "proc");
  ASSERT_TRUE(p.wait_for_stderr("run scenario=", 30s)) << p.stderr_text();
  // Signal once the run is under way (its CSV has rows), not merely started.
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (slurp(dir / "run.csv").find('\n', slurp(dir / "run.csv").find('\n') + 1) ==
             std::string::npos &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  p.signal(SIGTERM);
  const auto code = p.wait(30s);
  ASSERT_TRUE(code.has_value()) << "no exit within 30 s of SIGTERM";
  EXPECT_EQ(*code, 4) << p.stderr_text();
  std::ifstream in(dir / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["finite"].get<bool>());
  EXPECT_GT(j["duration_s"].get<double>(), 0.0);
  EXPECT_LT(j["duration_s"].get<double>(), 1e6);
}

TEST(SimCliTest, CompareWritesTableCsvsAndOverlaidFigures) {
  const fs::path dir = scratch("compare");
  const Result r = run_sim("compare-run", {"--compare", "t5.1", "t3.1", "--set", "duration_s=30",
                                           "--out", dir.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(dir / "compare.md");
  EXPECT_NE(md.find("t5.1"), std::string::npos) << md;
  EXPECT_NE(md.find("100 Hz"), std::string::npos) << md;         // rates
  EXPECT_NE(md.find("steady window"), std::string::npos) << md;  // steady window
  const auto rows = table_rows(md);
  ASSERT_EQ(rows.size(), 2u) << md;
  EXPECT_EQ(rows[0][0], "t5.1");
  EXPECT_EQ(rows[1][0], "t3.1");
  for (const auto& row : rows) {
    // scenario, scheme, feedback, settling, max, RMS, heading, |X|, |Y|, |N|, energy, saturated
    ASSERT_EQ(row.size(), 12u) << md;
    EXPECT_EQ(row[1], "observer_controller");
    EXPECT_EQ(row[2], "state");
    EXPECT_TRUE(is_number(row[3]) || row[3] == "—") << row[3];
    for (size_t i = 4; i < row.size(); ++i) EXPECT_TRUE(is_number(row[i])) << i << ": " << row[i];
  }
  EXPECT_EQ(table_rows(r.out), rows) << "stdout and compare.md differ:\n" << r.out;
  for (const char* id : {"t5.1", "t3.1"}) {
    EXPECT_EQ(count_lines(dir / (std::string(id) + ".csv")), 30u * 100u + 2u) << id;
  }
  for (const char* stem : {"compare_xy", "compare_errors", "compare_thrust"}) {
    expect_figure(dir, stem);
  }
}

TEST(SimCliTest, CompareNeedsTwoScenarios) {
  const Result r = run_sim("compare-one", {"--compare", "t5.1"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("--compare"), std::string::npos) << r.err;
}

TEST(SimCliTest, CompareRejectsABadScenarioBeforeRunning) {
  const Result r = run_sim("compare-bad", {"--compare", "t5.1", "no_such_scenario.pbtxt"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no_such_scenario.pbtxt"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("run batch=compare"), std::string::npos) << r.err;
}

TEST(SimCliTest, SigtermDuringCompareFinishesTheRunAndPrintsItsRow) {
  // Each run takes seconds (20000 s simulated, no CSV): the signal lands during the first.
  const fs::path dir = scratch("compare-sigterm");
  testing::Process p(
      {ALONGSIDE_SIM_BIN, "--compare", "t5.1", "t3.1", "t5.1", "--set", "duration_s=20000"}, dir);
  ASSERT_TRUE(p.wait_for_stderr("run batch=compare index=1/3", 30s)) << p.stderr_text();
  p.signal(SIGTERM);
  const auto code = p.wait(120s);
  ASSERT_TRUE(code.has_value()) << "no exit within 120 s of SIGTERM";
  EXPECT_EQ(*code, 4) << p.stderr_text();
  const auto rows = table_rows(p.stdout_text());
  ASSERT_EQ(rows.size(), 1u) << p.stdout_text();
  EXPECT_EQ(rows[0][0], "t5.1");
  EXPECT_EQ(p.stderr_text().find("index=2/3"), std::string::npos) << p.stderr_text();
}

TEST(SimCliTest, StudyRobustnessHasOneRowPerCaseAndAFigureEach) {
  const fs::path dir = scratch("study");
  const Result r = run_sim("study-run", {"--study", "robustness", "--study-scenarios", "t5.1,t3.1",
                                         "--set", "duration_s=20", "--out", dir.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(dir / "robustness.md");
  const auto rows = table_rows(md);
  const std::vector<std::string> cases = {"ideal", "model_errors", "current", "bias",
                                          "noise", "saturation",   "all",     "all_saturated"};
  ASSERT_EQ(rows.size(), cases.size()) << md;
  for (size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(rows[i][0], cases[i]);
    // Per scenario: max, RMS, heading, velocity, settling, saturated, energy.
    ASSERT_EQ(rows[i].size(), 1u + 2u * 7u) << md;
    for (size_t j = 1; j < rows[i].size(); ++j) {
      const bool settling = (j - 1) % 7 == 4;
      EXPECT_TRUE(is_number(rows[i][j]) || (settling && rows[i][j] == "—"))
          << cases[i] << " column " << j << ": " << rows[i][j];
    }
    // The line saying which scheme had the smaller steady error.
    EXPECT_NE(md.find("- **" + cases[i] + "**: "), std::string::npos) << cases[i];
    expect_figure(dir, "robustness_" + cases[i]);
  }
  EXPECT_EQ(table_rows(r.out), rows) << r.out;
}

TEST(SimCliTest, UnknownStudyIsRejectedNamingTheValidOnes) {
  const Result r = run_sim("study-bad", {"--study", "nonsense"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE((r.err + r.out).find("robustness"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace alongside
