// alongside-sim as a user runs it: exit codes, the summary shape, bad input, signals.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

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
                          "--log-level", "--list-scenarios", "--print-scenario", "--help-config"}) {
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
  testing::Process p(
      {ALONGSIDE_SIM_BIN, "t5.1", "--set", "duration_s=1000000", "--set",
       "leader.plan[0].sine.duration_s=1000000", "--summary-json", (dir / "summary.json").string()},
      dir / "proc");
  ASSERT_TRUE(p.wait_for_stderr("run scenario=", 30s)) << p.stderr_text();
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

}  // namespace
}  // namespace alongside
