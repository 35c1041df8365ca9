// The virtual-vehicle scenarios T4.1, T4.2, T5.2 and dynamic synchronization T4.4
// (coordination.md sec. 5, 6, 8, 8b) closed loop.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include "tests/scenario/scenario_fixture.h"

namespace alongside::sim {
namespace {

using testing::builtin;
using testing::run_and_record;

TEST(VirtualVehicleScenarioTest, T52ThesisLawHoversAtTheFiveCentimetreLevel) {
  // The thesis law (4.16) with Table 5.2's gains lags the leader by about K_p^-1 M* L1 x_dot_r
  // (coordination.md 8b: 0.052 m max); we hold it to that documented bound.
  const Summary s = run_and_record(builtin("t5.2"), "t5.2");
  ASSERT_TRUE(s.finite);
  EXPECT_EQ(s.scheme, "virtual_vehicle");
  EXPECT_EQ(s.feedback, "state");
  EXPECT_LT(s.max_position_error_m, 0.06);
  EXPECT_LT(s.rms_position_error_m, 0.04);
}

TEST(VirtualVehicleScenarioTest, T52WithAccelerationFeedforwardIsUnder5cm) {
  const Summary s = run_and_record(builtin("t5.2", {"coordination.acceleration_feedforward=true"}),
                                   "t5.2+feedforward");
  ASSERT_TRUE(s.finite);
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_LT(s.max_position_error_m, 0.05);
  EXPECT_LT(s.max_position_error_m, 0.035);  // our level: 0.032 m
}

TEST(VirtualVehicleScenarioTest, T41StateFeedbackUnder5cm) {
  const Summary s = run_and_record(builtin("t4.1"), "t4.1");
  ASSERT_TRUE(s.finite);
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_LT(s.max_position_error_m, 0.05);
}

TEST(VirtualVehicleScenarioTest, T42OutputFeedbackWithPolePlacedGainsUnder5cm) {
  const Summary s = run_and_record(builtin("t4.2"), "t4.2");
  ASSERT_TRUE(s.finite);
  EXPECT_EQ(s.feedback, "output");
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_LT(s.max_position_error_m, 0.05);
}

TEST(VirtualVehicleScenarioTest, T42WithTheOcrGainsLagsAsTheTranscriptionSays) {
  // coordination.md 8b: the OCR'd gains leave 0.44 m (sway K_p = 24 too low for the lag);
  // the acceleration feedforward cuts that to 0.017 m.
  const std::vector<std::string> ocr = {
      "coordination.gains.kp.diag=[9,24,6]", "coordination.gains.kd.diag=[4,16,32]",
      "coordination.gains.a.diag=[2,2,5]", "coordination.gains.b.diag=[6,6,6]"};
  const Summary thesis = run_and_record(builtin("t4.2", ocr), "t4.2-ocr-gains");
  ASSERT_TRUE(thesis.finite);
  EXPECT_GT(thesis.max_position_error_m, 0.3);
  EXPECT_LT(thesis.max_position_error_m, 0.6);
  std::vector<std::string> ff = ocr;
  ff.push_back("coordination.acceleration_feedforward=true");
  const Summary with_ff = run_and_record(builtin("t4.2", ff), "t4.2-ocr-gains+feedforward");
  ASSERT_TRUE(with_ff.finite);
  EXPECT_LT(with_ff.max_position_error_m, 0.05);
}

class VirtualVehicleRateTest : public ::testing::TestWithParam<std::string> {};

TEST_P(VirtualVehicleRateTest, SteadyStateWithin20PercentAt50And200Hz) {
  const std::string id = GetParam();
  const Summary at100 = run_and_record(builtin(id), id + "@100Hz");
  for (const char* rate : {"50", "200"}) {
    const Summary s =
        run_and_record(builtin(id, {std::string("control_rate_hz=") + rate, "plant_rate_hz=200"}),
                       id + "@" + rate + "Hz");
    ASSERT_TRUE(s.finite);
    EXPECT_NEAR(s.max_position_error_m, at100.max_position_error_m,
                0.2 * at100.max_position_error_m)
        << rate;
    EXPECT_NEAR(s.rms_position_error_m, at100.rms_position_error_m,
                0.2 * at100.rms_position_error_m)
        << rate;
  }
}

INSTANTIATE_TEST_SUITE_P(Thesis, VirtualVehicleRateTest, ::testing::Values("t5.2", "t4.2"),
                         [](const auto& p) {
                           std::string n = p.param;
                           for (char& ch : n) {
                             if (ch == '.') ch = '_';
                           }
                           return n;
                         });

// --- Dynamic synchronization --------------------------------------------------------------

struct ApproachTrace {
  Summary summary;
  double initial_offset_m = 0.0;
  double overshoot_m = 0.0;  // how far the error went past zero along the initial offset
  double error_at_60_s = -1.0;
};

ApproachTrace approach(const SimulationSetup& setup, const std::string& tag) {
  ApproachTrace tr;
  Eigen::Vector2d dir = Eigen::Vector2d::Zero();
  RunOptions o;
  o.on_sample = [&](const Sample& x) {
    const Eigen::Vector2d e = x.follower.eta_n.head<2>() - x.x_r_n.head<2>();
    if (x.t_s == 0.0) {
      tr.initial_offset_m = e.norm();
      dir = e / e.norm();
    }
    tr.overshoot_m = std::max(tr.overshoot_m, -e.dot(dir));
    if (std::abs(x.t_s - 60.0) < 1e-9) tr.error_at_60_s = e.norm();
  };
  tr.summary = run_and_record(setup, tag, o);
  return tr;
}

TEST(DynamicSyncScenarioTest, T44DocksSmoothlyWithoutOvershoot) {
  const ApproachTrace tr = approach(builtin("t4.4"), "t4.4");
  ASSERT_TRUE(tr.summary.finite);
  EXPECT_GT(tr.initial_offset_m, 7.5);
  EXPECT_LE(tr.overshoot_m, 0.05 * tr.initial_offset_m);
  // The thesis law's virtual-vehicle lag remains (about 3 cm); with the feedforward option
  // the docking error goes under a millimetre.
  EXPECT_LT(tr.error_at_60_s, 0.05);
  EXPECT_LT(tr.summary.max_position_error_m, 0.05);
  const ApproachTrace ff =
      approach(builtin("t4.4", {"coordination.acceleration_feedforward=true"}), "t4.4+feedforward");
  ASSERT_TRUE(ff.summary.finite);
  EXPECT_LE(ff.overshoot_m, 0.05 * ff.initial_offset_m);
  EXPECT_LT(ff.summary.max_position_error_m, 0.002);
}

TEST(DynamicSyncScenarioTest, T44WithoutShapingNeedsFarMoreThrust) {
  const Summary shaped = run_and_record(builtin("t4.4"), "t4.4");
  const Summary step =
      run_and_record(builtin("t4.4", {"coordination.dynamic_sync.enabled=false"}), "t4.4-step");
  ASSERT_TRUE(shaped.finite && step.finite);
  EXPECT_LT(shaped.max_abs_tau_b.head<2>().maxCoeff(),
            0.1 * step.max_abs_tau_b.head<2>().maxCoeff());
}

// A scheduled station change at 120 s, from 1 m to 3 m to port, on the Ch. 5 track.
struct ChangeCase {
  std::string id;
  bool shaped;
};

// Peak horizontal thrust after the change over the peak of the minute before it.
double spike_ratio(const ChangeCase& c) {
  std::vector<std::string> o = {"setpoint_changes[0].at_s=120", "setpoint_changes[0].distance_m=3",
                                "setpoint_changes[0].bearing_rad=-1.5707963267948966"};
  if (c.shaped) o.push_back("coordination.dynamic_sync.enabled=true");
  double before = 0.0, after = 0.0;
  RunOptions opt;
  opt.steady_from_s = 220.0;  // the new station, once the glide is over
  opt.on_sample = [&](const Sample& x) {
    const double f = x.tau_b_applied.head<2>().norm();
    if (x.t_s >= 60.0 && x.t_s < 120.0) before = std::max(before, f);
    if (x.t_s >= 120.0 && x.t_s < 200.0) after = std::max(after, f);
  };
  const Summary s =
      run_and_record(builtin(c.id, o), c.id + (c.shaped ? "+change+sync" : "+change"), opt);
  EXPECT_TRUE(s.finite);
  // Afterwards the new station is held as well as if the run had started there (the virtual
  // vehicle's lag grows with the offset on a curved track: 0.12 m at 3 m for t5.2).
  RunOptions same_window;
  same_window.steady_from_s = 220.0;
  const Summary there = run(builtin(c.id, {"reference.distance_m=3"}), same_window);
  EXPECT_NEAR(s.max_position_error_m, there.max_position_error_m,
              0.1 * there.max_position_error_m + 1e-3);
  std::printf("[ figures  ] %s: peak |tau_xy| %.3g N before, %.3g N after the change (x%.3g)\n",
              c.id.c_str(), before, after, after / before);
  return after / before;
}

// With dynamic synchronization (lambda 0.77, Omega 0.2 rad/s) the 2 m change costs at most
// this factor over the steady peak (measured: x4.9 observer-controller, x1.6 virtual
// vehicle); a step costs more than ten times that (x4400 and x170).
constexpr double kShapedSpikeFactor = 6.0;

class SetpointChangeTest : public ::testing::TestWithParam<std::string> {};

TEST_P(SetpointChangeTest, ShapedChangeHasNoThrustSpikeWhereAStepDoes) {
  EXPECT_LT(spike_ratio({GetParam(), true}), kShapedSpikeFactor);
  EXPECT_GT(spike_ratio({GetParam(), false}), 10.0 * kShapedSpikeFactor);
}

INSTANTIATE_TEST_SUITE_P(Chapter5, SetpointChangeTest, ::testing::Values("t5.1", "t5.2"),
                         [](const auto& p) {
                           std::string n = p.param;
                           for (char& ch : n) {
                             if (ch == '.') ch = '_';
                           }
                           return n;
                         });

}  // namespace
}  // namespace alongside::sim
