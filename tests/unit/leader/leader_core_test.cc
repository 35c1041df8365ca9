// LeaderTwin is the simulator's leader (same plant, autopilot, plant grid), and position_fix()
// of its state decodes back to the same pose and velocity through AIS and WGS84.
#include "services/leader/leader_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/model/angles.h"
#include "common/sim/scenario_setup.h"

namespace alongside::leader {
namespace {

sim::SimulationSetup t51(double duration_s) {
  sim::SimulationSetup s = sim::setup_from_config(config::load_scenario("t5.1"));
  s.duration_s = duration_s;
  return s;
}

TEST(LeaderTwin, MatchesTheSimulatorsLeaderAtEveryControlStep) {
  const sim::SimulationSetup setup = t51(20.0);
  LeaderTwin twin(setup);
  double max_diff = 0.0;
  int samples = 0;
  sim::RunOptions options;
  options.on_sample = [&](const sim::Sample& s) {
    const model::VesselState x = twin.state_at(s.t_s);
    max_diff = std::max(max_diff, (x.eta_n - s.leader.eta_n).norm());
    max_diff = std::max(max_diff, (x.nu_b - s.leader.nu_b).norm());
    ++samples;
  };
  (void)sim::run(setup, options);
  EXPECT_GT(samples, 1000);
  EXPECT_LT(max_diff, 1e-9);
}

TEST(LeaderTwin, ReportsBetweenPlantStepsAreExactPartialSteps) {
  const sim::SimulationSetup setup = t51(10.0);
  LeaderTwin a(setup);
  LeaderTwin b(setup);
  // 7 Hz does not divide the 200 Hz plant grid: the partial step lands near the grid state.
  const double t_s = 3.0 / 7.0;
  const model::VesselState mid = a.state_at(t_s);
  EXPECT_LE(a.time_s(), t_s);
  EXPECT_GT(a.time_s() + a.plant_step_s(), t_s);
  b.advance_to(a.time_s() + a.plant_step_s());
  const double alpha = (t_s - a.time_s()) / a.plant_step_s();
  const Eigen::Vector3d lerp = (1 - alpha) * a.state().eta_n + alpha * b.state().eta_n;
  EXPECT_LT((mid.eta_n - lerp).norm(), 1e-6);
}

TEST(PositionFix, RoundTripsThroughAisAndWgs84) {
  const ais::LocalNedFrame frame({63.45, 10.38});
  model::VesselState x;
  x.eta_n << 1234.5, -678.9, 2.0 * 3.14159265358979 + 0.3;  // heading not wrapped
  x.nu_b << 2.0, 0.1, 0.01;
  const ais::PositionFix fix = position_fix(x, frame, 257'000'001, 42, 1'700'000'000'123'000'000);
  const ais::Result<ais::PositionReport> report = ais::encode(fix);
  ASSERT_TRUE(report.ok());
  ASSERT_TRUE(ais::validate(report.value()).ok());
  EXPECT_EQ(report.value().sequence_number, 42U);
  EXPECT_EQ(report.value().utc_second, 20);
  const ais::Result<ais::PositionFix> back = ais::decode(report.value());
  ASSERT_TRUE(back.ok());
  const ais::GeoPoint p = *back.value().position;
  EXPECT_LT((frame.to_ned_2d(p) - x.eta_n.head<2>()).norm(), 1e-6);
  EXPECT_NEAR(model::wrap_to_pi(frame.heading_in_frame(p, *back.value().heading_rad) - x.eta_n.z()),
              0.0, 1e-9);
  const Eigen::Vector3d v_n = x.eta_dot_n();
  EXPECT_NEAR(*back.value().sog_mps, v_n.head<2>().norm(), 1e-9);
  EXPECT_NEAR(model::wrap_to_pi(frame.heading_in_frame(p, *back.value().cog_rad) -
                                std::atan2(v_n.y(), v_n.x())),
              0.0, 1e-9);
  EXPECT_NEAR(*back.value().rate_of_turn_radps, 0.01, 1e-12);
}

TEST(PositionFix, CourseIsNotAvailableAtRest) {
  const ais::LocalNedFrame frame({63.45, 10.38});
  const ais::PositionFix fix = position_fix(model::VesselState{}, frame, 257'000'001, 0, 0);
  EXPECT_FALSE(fix.cog_rad.has_value());
  EXPECT_TRUE(ais::encode(fix).ok());
}

TEST(StaticVoyageData, DefaultsValidateAndCarryTheScaledHull) {
  const ais::StaticVoyageData d =
      static_voyage_data({257'000'001, "ALONGSIDE LEADER", "LEADER1"}, 0, 0);
  EXPECT_TRUE(ais::validate(d).ok());
  const auto hull = ais::hull_geometry(d);
  ASSERT_TRUE(hull.has_value());
  EXPECT_DOUBLE_EQ(hull->length_m, 68.0);
  EXPECT_DOUBLE_EQ(hull->beam_m, 12.0);
  EXPECT_FALSE(ais::validate(static_voyage_data({257'000'001, "lower", ""}, 0, 0)).ok());
}

}  // namespace
}  // namespace alongside::leader
