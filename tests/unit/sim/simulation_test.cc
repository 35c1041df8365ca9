#include "common/sim/simulation.h"

#include <gtest/gtest.h>

#include <numbers>
#include <vector>

namespace alongside::sim {
namespace {

Eigen::Matrix3d diag(double a, double b, double c) { return Eigen::Vector3d(a, b, c).asDiagonal(); }

// A short T5.1-like setup built by hand (no config), 40 s.
SimulationSetup small_setup() {
  SimulationSetup s;
  s.scenario_id = "unit";
  s.duration_s = 40.0;
  s.leader_params = model::cybership_iii();
  s.follower_params = model::cybership_ii();
  s.leader_initial.eta_n << 0, 0, std::numbers::pi / 4;
  s.leader_initial.nu_b << std::hypot(0.1, 0.1), 0, 0;
  s.leader_plan = control::ManoeuvrePlan(s.leader_initial.eta_n, std::hypot(0.1, 0.1));
  s.leader_plan.add(control::SineSegment{1e6, 0.1, 1.0, 0.1, 0.0});
  s.follower_initial.eta_n << -2, 2, std::numbers::pi / 4;
  s.reference = {1.0, -std::numbers::pi / 2, 0.0};
  s.gains.kp = diag(20, 50, 20);
  s.gains.kd = diag(10, 20, 20);
  s.gains.l1 = diag(4, 4, 2);
  s.gains.l2 = diag(41, 41, 21);
  s.gains.lambda = diag(0.1, 0.1, 0.1);
  s.estimator_initial.follower_pose_guess_n << -2.1, 1.9, std::numbers::pi / 4 - 0.1;
  return s;
}

SimulationSetup noisy_setup() {
  SimulationSetup s = small_setup();
  s.environment.bias_noise_sigma_b << 0.05, 0.05, 0.05;
  s.environment.measurement_sigma_n << 0.02, 0.02, 0.02;
  return s;
}

std::vector<double> trace(const SimulationSetup& s) {
  std::vector<double> out;
  RunOptions o;
  o.on_sample = [&](const Sample& x) { out.push_back(x.position_error_m); };
  run(s, o);
  return out;
}

TEST(SimulationTest, DeterministicForASeed) {
  const SimulationSetup s = noisy_setup();
  EXPECT_EQ(trace(s), trace(s));
  SimulationSetup other = s;
  other.seed = 2;
  EXPECT_NE(trace(s), trace(other));
}

TEST(SimulationTest, OneSamplePerControlStepIncludingBothEnds) {
  const std::vector<double> t = trace(small_setup());
  EXPECT_EQ(t.size(), 40u * 100u + 1u);
}

TEST(SimulationTest, SettlingTimeIsWhenTheErrorLastLeftTheBand) {
  SimulationSetup s = small_setup();
  double last_above = -1.0;
  RunOptions o;
  o.on_sample = [&](const Sample& x) {
    if (x.position_error_m >= 0.05) last_above = x.t_s;
  };
  const Summary sum = run(s, o);
  ASSERT_TRUE(sum.settling_time_s.has_value());
  EXPECT_GT(last_above, 0.0);
  EXPECT_DOUBLE_EQ(*sum.settling_time_s, last_above + 0.01);
  // A threshold never reached within the run gives no settling time.
  RunOptions strict;
  strict.settling_threshold_m = 1e-9;
  EXPECT_FALSE(run(s, strict).settling_time_s.has_value());
}

TEST(SimulationTest, SteadyWindowDefaultsToHalfTheDuration) {
  const Summary sum = run(small_setup());
  EXPECT_DOUBLE_EQ(sum.steady_from_s, 20.0);
  RunOptions o;
  o.steady_from_s = 35.0;
  const Summary later = run(small_setup(), o);
  EXPECT_DOUBLE_EQ(later.steady_from_s, 35.0);
  EXPECT_LE(later.max_position_error_m, sum.max_position_error_m);
}

TEST(SimulationTest, SaturationClipsAppliedThrustAndIsCounted) {
  SimulationSetup s = small_setup();
  s.follower_thrust_limits = model::ThrustLimits{2.0, 1.5, 1.5};
  bool saw_clip = false;
  RunOptions o;
  o.on_sample = [&](const Sample& x) {
    EXPECT_LE(std::abs(x.tau_b_applied.x()), 2.0);
    EXPECT_LE(std::abs(x.tau_b_applied.y()), 1.5);
    EXPECT_LE(std::abs(x.tau_b_applied.z()), 1.5);
    saw_clip |= x.saturated;
  };
  const Summary sum = run(s, o);
  EXPECT_TRUE(saw_clip);
  EXPECT_GT(sum.saturated_fraction, 0.0);
  EXPECT_LT(sum.saturated_fraction, 1.0);
  EXPECT_LE(sum.max_abs_tau_b.x(), 2.0);
}

TEST(SimulationTest, RejectsAPlantRateThatIsNotAMultipleOfTheControlRate) {
  SimulationSetup s = small_setup();
  s.plant_rate_hz = 150.0;
  EXPECT_THROW(run(s), std::invalid_argument);
}

TEST(SimulationTest, StopRequestEndsTheRunEarly) {
  int calls = 0;
  RunOptions o;
  o.should_stop = [&] { return ++calls >= 100; };
  const Summary sum = run(small_setup(), o);
  EXPECT_TRUE(sum.stopped_early);
  EXPECT_NEAR(sum.duration_s, 0.99, 1e-9);
}

}  // namespace
}  // namespace alongside::sim
