#include "common/sim/output.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

namespace alongside::sim {
namespace {

TEST(SummaryJsonTest, HasExactlyTheDocumentedShape) {
  Summary s;
  s.scenario = "t5.1";
  s.scheme = "observer_controller";
  s.feedback = "state";
  s.duration_s = 300.0;
  s.settling_time_s = 13.5;
  s.steady_from_s = 150.0;
  s.max_position_error_m = 0.01;
  s.max_abs_tau_b << 1.0, -2.0, 3.0;
  const auto j = nlohmann::json::parse(summary_json(s));
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys, (std::vector<std::string>{"duration_s", "feedback", "finite", "max_abs_tau_b",
                                            "saturated_fraction", "scenario", "scheme",
                                            "settling_time_s", "steady_state"}));
  std::vector<std::string> steady;
  for (const auto& [k, v] : j["steady_state"].items()) steady.push_back(k);
  std::sort(steady.begin(), steady.end());
  EXPECT_EQ(steady,
            (std::vector<std::string>{"from_s", "max_heading_error_rad", "max_position_error_m",
                                      "max_velocity_error_m_s", "rms_position_error_m"}));
  EXPECT_EQ(j["settling_time_s"].get<double>(), 13.5);
  EXPECT_EQ(j["max_abs_tau_b"].size(), 3u);
  EXPECT_EQ(j["max_abs_tau_b"][1].get<double>(), -2.0);
  EXPECT_TRUE(j["finite"].get<bool>());
}

TEST(SummaryJsonTest, UnsettledRunHasNullSettlingTime) {
  Summary s;
  s.finite = false;
  const auto j = nlohmann::json::parse(summary_json(s));
  EXPECT_TRUE(j["settling_time_s"].is_null());
  EXPECT_FALSE(j["finite"].get<bool>());
}

TEST(CsvWriterTest, EveryRowHasOneValuePerColumn) {
  std::ostringstream out;
  CsvWriter w(out);
  Sample s;
  s.t_s = 1.25;
  s.follower.eta_n << 1, 2, 3;
  w.write(s);
  w.write(s);
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ',') + 1, static_cast<long>(csv_columns().size()));
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ',') + 1,
              static_cast<long>(csv_columns().size()));
    EXPECT_EQ(line.rfind("1.25,", 0), 0u);
  }
  EXPECT_EQ(rows, 2);
}

}  // namespace
}  // namespace alongside::sim
