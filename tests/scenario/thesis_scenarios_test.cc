// The thesis scenarios T3.1, T3.2, T3.3 and T5.1 (coordination.md sec. 8) closed loop.
#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <string>

#include "tests/scenario/scenario_fixture.h"

namespace alongside::sim {
namespace {

using testing::builtin;
using testing::run_and_record;

// Thesis levels. Ch. 5: "well below 0.05 m" after settling (T5.1). Table 3.4: the largest
// along-track error seen in the 0.2 m/s replenishment experiments, 0.0783 m (T3.3). Sec. 3.2.3
// shows T3.1 uniformly ultimately bounded, without a number: we hold it to the 0.05 m level.
constexpr double kWellBelow5cm = 0.02;
constexpr double kTable34Max02 = 0.0783;

TEST(ThesisScenarioTest, T51StateFeedbackSettlesWellBelow5cm) {
  const Summary s = run_and_record(builtin("t5.1"), "t5.1");
  ASSERT_TRUE(s.finite);
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_LT(*s.settling_time_s, 30.0);
  EXPECT_LT(s.max_position_error_m, kWellBelow5cm);
  EXPECT_LT(s.max_heading_error_rad, 0.01);
  EXPECT_EQ(s.scheme, "observer_controller");
  EXPECT_EQ(s.feedback, "state");
}

TEST(ThesisScenarioTest, T31StateFeedbackIsUltimatelyBounded) {
  const Summary s = run_and_record(builtin("t3.1"), "t3.1");
  ASSERT_TRUE(s.finite);
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_LT(s.max_position_error_m, 0.05);
}

TEST(ThesisScenarioTest, T32OutputFeedbackStillLeaderConvergesExponentially) {
  double error_at_20 = -1.0, error_at_40 = -1.0, error_at_60 = -1.0;
  RunOptions o;
  o.on_sample = [&](const Sample& x) {
    if (std::abs(x.t_s - 20.0) < 1e-9) error_at_20 = x.position_error_m;
    if (std::abs(x.t_s - 40.0) < 1e-9) error_at_40 = x.position_error_m;
    if (std::abs(x.t_s - 60.0) < 1e-9) error_at_60 = x.position_error_m;
  };
  const Summary s = run_and_record(builtin("t3.2"), "t3.2", o);
  ASSERT_TRUE(s.finite);
  EXPECT_EQ(s.feedback, "output");
  EXPECT_LT(error_at_60, 1e-3);  // the issue's level: under 1 mm after 60 s
  // Exponential: the error keeps shrinking by a large factor every 20 s (until round-off).
  EXPECT_LT(error_at_40, 1e-2 * error_at_20);
  EXPECT_LT(error_at_60, std::max(1e-2 * error_at_40, 1e-12));
  EXPECT_LT(s.max_position_error_m, 1e-9);
}

TEST(ThesisScenarioTest, T33OutputFeedbackCurvedUnrepStaysUnderTable34) {
  const Summary s = run_and_record(builtin("t3.3"), "t3.3");
  ASSERT_TRUE(s.finite);
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_LT(s.max_position_error_m, kTable34Max02);
  // Regression guard at our own level (about 2 mm; see the issue note).
  EXPECT_LT(s.max_position_error_m, 0.005);
}

SimulationSetup straight_unrep(bool linear_plant) {
  // T3.3's gains with a non-accelerating leader: a straight leg at 0.2 m/s.
  SimulationSetup s = builtin("t3.3");
  s.leader_initial.eta_n.z() = 0.0;
  s.leader_initial.nu_b << 0.2, 0.0, 0.0;
  s.leader_plan = control::ManoeuvrePlan(s.leader_initial.eta_n, 0.2);
  s.leader_plan.add(control::StraightSegment{1e6, 0.2});
  if (linear_plant) s.follower_params = model::with_model_errors(s.follower_params, 1.0, true);
  return s;
}

TEST(ThesisScenarioTest, OutputFeedbackConvergesExponentiallyBehindAConstantVelocityLeader) {
  // With the plant equal to the control model (linear damping) the error goes to zero; the
  // real plant's unmodelled D_N acts as a constant force and leaves a small offset.
  const Summary linear = run_and_record(straight_unrep(true), "straight-0.2-linear-plant");
  ASSERT_TRUE(linear.finite);
  EXPECT_LT(linear.max_position_error_m, 1e-4);
  const Summary nonlinear = run_and_record(straight_unrep(false), "straight-0.2");
  ASSERT_TRUE(nonlinear.finite);
  EXPECT_LT(nonlinear.max_position_error_m, 2e-3);
}

TEST(ThesisScenarioTest, MeasurementHoldBiasIsRemovedByTheRk4AveragedLaw) {
  // coordination.md 8b: holding the measurement across a 50 Hz step biases x_ddot_r_hat by
  // about L2 V T / 2; the RK4-averaged evaluation of the law removes it.
  SimulationSetup s = straight_unrep(true);
  s.control_rate_hz = 50.0;
  s.discretization = control::Discretization::kMeasurementHold;
  const Summary held = run_and_record(s, "straight-0.2-50Hz-hold");
  s.discretization = control::Discretization::kRk4Averaged;
  const Summary averaged = run_and_record(s, "straight-0.2-50Hz-rk4avg");
  ASSERT_TRUE(held.finite && averaged.finite);
  EXPECT_GT(held.max_position_error_m, 0.01);
  EXPECT_LT(averaged.max_position_error_m, 1e-4);
}

// --- The same results at 50, 100 and 200 Hz control rates (within 20 %) ----------------------

struct RateCase {
  std::string id;
  bool compare_settling;
};

void PrintTo(const RateCase& c, std::ostream* os) { *os << c.id; }

class ControlRateTest : public ::testing::TestWithParam<RateCase> {};

TEST_P(ControlRateTest, SteadyStateWithin20PercentAt50And200Hz) {
  const RateCase& c = GetParam();
  const Summary at100 = run_and_record(builtin(c.id), c.id + "@100Hz");
  ASSERT_TRUE(at100.finite);
  for (const char* rate : {"50", "200"}) {
    const Summary s =
        run_and_record(builtin(c.id, {std::string("control_rate_hz=") + rate, "plant_rate_hz=200"}),
                       c.id + "@" + rate + "Hz");
    ASSERT_TRUE(s.finite) << rate;
    if (c.compare_settling) {
      ASSERT_TRUE(s.settling_time_s && at100.settling_time_s);
      EXPECT_NEAR(*s.settling_time_s, *at100.settling_time_s, 0.2 * *at100.settling_time_s)
          << rate << " Hz";
    }
    if (c.id == "t3.2") {
      // Exponentially converged to round-off: hold it to far below the 1 mm level instead.
      EXPECT_LT(s.max_position_error_m, 1e-6) << rate;
      continue;
    }
    EXPECT_NEAR(s.max_position_error_m, at100.max_position_error_m,
                0.2 * at100.max_position_error_m)
        << rate << " Hz";
    EXPECT_NEAR(s.rms_position_error_m, at100.rms_position_error_m,
                0.2 * at100.rms_position_error_m)
        << rate << " Hz";
    EXPECT_NEAR(s.max_heading_error_rad, at100.max_heading_error_rad,
                0.2 * at100.max_heading_error_rad)
        << rate << " Hz";
  }
}

// T3.1 and T3.3 command unsaturated transient forces of 300-2000 N on a 24 kg model, and
// their error hovers near the 0.05 m threshold during the transient, so their settling
// times move by more than 20 % with the rate (reported in the issue note); their steady
// states do not.
INSTANTIATE_TEST_SUITE_P(Thesis, ControlRateTest,
                         ::testing::Values(RateCase{"t5.1", true}, RateCase{"t3.1", false},
                                           RateCase{"t3.2", true}, RateCase{"t3.3", false}),
                         [](const auto& p) {
                           std::string n = p.param.id;
                           for (char& ch : n)
                             if (ch == '.') ch = '_';
                           return n;
                         });

// --- Bad runs --------------------------------------------------------------------------------

TEST(NonFiniteRunTest, DivergenceStopsTheRunNamingTheSignalAndTime) {
  // A 2 Hz control loop puts T5.1's observer (L2 = 41) outside RK4's stability region: it
  // diverges to infinity, and the run must stop there.
  const Summary s = run(builtin("t5.1", {"control_rate_hz=2", "plant_rate_hz=2"}));
  EXPECT_FALSE(s.finite);
  EXPECT_FALSE(s.non_finite_signal.empty());
  EXPECT_GT(s.non_finite_time_s, 0.0);
  EXPECT_LT(s.non_finite_time_s, 300.0);
  EXPECT_FALSE(s.settling_time_s.has_value());
}

}  // namespace
}  // namespace alongside::sim
