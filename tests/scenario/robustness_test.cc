// Robustness of T5.1 (thesis Sec. 5.3, coordination.md sec. 9): each disturbance alone and all
// at once. The scheme is only ultimately bounded under them; each case asserts a bound and
// reports the figures it reached.
#include <gtest/gtest.h>

#include <algorithm>
#include <ostream>
#include <string>
#include <vector>

#include "tests/scenario/scenario_fixture.h"

namespace alongside::sim {
namespace {

const std::vector<std::string> kModelErrors = {"control_model.parameter_scale=1.5",
                                               "control_model.linear_damping_only=true"};
// (5.6) v_c = -[0, 0.2, 0] - [0.1, 0.1, 0.1] sin(0.1 t)
const std::vector<std::string> kCurrent = {
    "environment.current.mean_n.y=-0.2", "environment.current.amplitude_n.x=-0.1",
    "environment.current.amplitude_n.y=-0.1", "environment.current.amplitude_n.z=-0.1",
    "environment.current.frequency_rad_s=0.1"};
// (5.7) w = [0, 0.1, 0] + [0.05, 0.05, 0.05] sin(0.1 t) + w_n, sigma(w_n) = 0.05 N
const std::vector<std::string> kBias = {
    "environment.bias.mean_b.y=0.1",         "environment.bias.amplitude_b.x=0.05",
    "environment.bias.amplitude_b.y=0.05",   "environment.bias.amplitude_b.z=0.05",
    "environment.bias.frequency_rad_s=0.1",  "environment.bias.noise_sigma_b.x=0.05",
    "environment.bias.noise_sigma_b.y=0.05", "environment.bias.noise_sigma_b.z=0.05"};
// (5.8) y = x + [0.01, 0.01, 0.01] sin(t) + v_n, sigma(v_n) = 0.02
const std::vector<std::string> kMeasurement = {
    "environment.measurement.amplitude_n.x=0.01",   "environment.measurement.amplitude_n.y=0.01",
    "environment.measurement.amplitude_n.z=0.01",   "environment.measurement.frequency_rad_s=1",
    "environment.measurement.noise_sigma_n.x=0.02", "environment.measurement.noise_sigma_n.y=0.02",
    "environment.measurement.noise_sigma_n.z=0.02"};
// Sec. 1 limits: |tau_X| <= 2 N, |tau_Y| <= 1.5 N, |tau_N| <= 1.5 N m.
const std::vector<std::string> kSaturation = {"follower.thrust_limits.enabled=true"};

struct Case {
  std::string name;
  std::vector<std::vector<std::string>> parts;
  double max_position_error_m;  // the bound asserted on the steady window (150-300 s)
  double max_heading_error_rad;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class RobustnessTest : public ::testing::TestWithParam<Case> {};

TEST_P(RobustnessTest, T51StaysBounded) {
  const Case& c = GetParam();
  std::vector<std::string> overrides;
  for (const auto& p : c.parts) overrides.insert(overrides.end(), p.begin(), p.end());
  // Bounded, not growing: the worst error of the last quarter of the run is no worse than
  // that of the third quarter (with a margin for noise).
  double third_quarter = 0.0, last_quarter = 0.0;
  RunOptions o;
  o.on_sample = [&](const Sample& x) {
    if (x.t_s >= 150.0 && x.t_s < 225.0)
      third_quarter = std::max(third_quarter, x.position_error_m);
    if (x.t_s >= 225.0) last_quarter = std::max(last_quarter, x.position_error_m);
  };
  const Summary s =
      testing::run_and_record(testing::builtin("t5.1", overrides), "t5.1+" + c.name, o);
  ASSERT_TRUE(s.finite);
  EXPECT_LT(s.max_position_error_m, c.max_position_error_m);
  EXPECT_LT(s.max_heading_error_rad, c.max_heading_error_rad);
  EXPECT_LE(last_quarter, 1.5 * third_quarter + 1e-3);
}

INSTANTIATE_TEST_SUITE_P(
    Sec53, RobustnessTest,
    ::testing::Values(Case{"model_errors", {kModelErrors}, 0.05, 0.05},
                      // The observer-controller has no integral action: the unmodelled drag of
                      // a 0.2-0.3 m/s cross current on Cybership II (about 3 N in sway, mostly
                      // through D_N) is held by Kp alone, 3 N / 50 N/m = 6 cm.
                      Case{"current", {kCurrent}, 0.1, 0.05}, Case{"bias", {kBias}, 0.05, 0.05},
                      Case{"measurement", {kMeasurement}, 0.1, 0.1},
                      Case{"saturation", {kSaturation}, 0.05, 0.05},
                      // Fig. 5.8: everything but saturation ("the combined disturbance vector
                      // ... is larger than the available control forces", Sec. 5.3.3).
                      Case{"all", {kModelErrors, kCurrent, kBias, kMeasurement}, 0.15, 0.1}),
    [](const auto& p) { return p.param.name; });

TEST(RobustnessFindingTest, AllDisturbancesExceedCybershipIIThrustLimits) {
  // What the thesis says and does not plot (Sec. 5.3.3): the combined disturbance is larger
  // than the model ship's actuators. With the limits on, the follower saturates most of the
  // time and is pushed off station; the run stays finite.
  std::vector<std::string> overrides;
  for (const auto& p : {kModelErrors, kCurrent, kBias, kMeasurement, kSaturation}) {
    overrides.insert(overrides.end(), p.begin(), p.end());
  }
  const Summary s =
      testing::run_and_record(testing::builtin("t5.1", overrides), "t5.1+all+saturation");
  ASSERT_TRUE(s.finite);
  EXPECT_GT(s.saturated_fraction, 0.5);
  EXPECT_GT(s.max_position_error_m, 0.15);  // worse than any unsaturated case above
}

}  // namespace
}  // namespace alongside::sim
