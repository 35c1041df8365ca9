#include "common/control/manoeuvre_plan.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/control/leader_autopilot.h"
#include "common/model/angles.h"
#include "common/model/plant.h"

namespace alongside::control {
namespace {

ManoeuvrePlan mixed_plan() {
  const double u = 0.1, a = 1.0, w = 0.1;
  ManoeuvrePlan plan(Eigen::Vector3d(0, 0, std::atan2(a * w, u)), std::hypot(u, a * w));
  plan.add(SineSegment{70.0, u, a, w, 0.0})
      .add(StraightSegment{30.0, std::nullopt})
      .add(TurnSegment{40.0, 0.05})
      .add(SpeedChangeSegment{20.0, 0.3})
      .add(TurnSegment{30.0, -0.02})
      .add(StraightSegment{20.0, 0.2})
      .add(HoldSegment{10.0});
  return plan;
}

TEST(ManoeuvrePlanTest, SineTrackIsTheThesisTrack) {
  // Started on the tangent heading, the sine track is N_d = U t, E_d = A sin(w t).
  const double u = 0.1, a = 1.0, w = 0.1;
  ManoeuvrePlan plan(Eigen::Vector3d(0, 0, std::atan2(a * w, u)), std::hypot(u, a * w));
  plan.add(SineSegment{1000.0, u, a, w, 0.0});
  for (double t : {0.0, 3.0, 17.0, 123.0}) {
    const TrajectoryPoint p = plan.at(t);
    EXPECT_NEAR(p.eta_n.x(), u * t, 1e-12);
    EXPECT_NEAR(p.eta_n.y(), a * std::sin(w * t), 1e-12);
    EXPECT_NEAR(p.eta_n.z(), std::atan2(a * w * std::cos(w * t), u), 1e-12);
  }
}

TEST(ManoeuvrePlanTest, DerivativesMatchFiniteDifferencesInEverySegment) {
  const ManoeuvrePlan plan = mixed_plan();
  const double h = 1e-5;
  for (double t = 0.5; t < plan.duration_s() + 20.0; t += 1.7) {
    const TrajectoryPoint p = plan.at(t);
    const Eigen::Vector3d v = (plan.at(t + h).eta_n - plan.at(t - h).eta_n) / (2 * h);
    const Eigen::Vector3d a = (plan.at(t + h).eta_dot_n - plan.at(t - h).eta_dot_n) / (2 * h);
    EXPECT_LT((p.eta_dot_n - v).norm(), 1e-6) << "t = " << t;
    EXPECT_LT((p.eta_ddot_n - a).norm(), 1e-5) << "t = " << t;
  }
}

TEST(ManoeuvrePlanTest, PoseIsContinuousAcrossSegments) {
  const ManoeuvrePlan plan = mixed_plan();
  for (double boundary : {70.0, 100.0, 140.0, 160.0, 190.0, 210.0, 220.0}) {
    const TrajectoryPoint before = plan.at(boundary - 1e-9);
    const TrajectoryPoint after = plan.at(boundary + 1e-9);
    EXPECT_LT((before.eta_n - after.eta_n).norm(), 1e-6) << "boundary " << boundary;
  }
  // The hold keeps the pose; past the plan the leader keeps its final course and speed (0).
  EXPECT_LT((plan.at(215.0).eta_n - plan.at(240.0).eta_n).norm(), 1e-9);
  EXPECT_NEAR(plan.at(215.0).eta_dot_n.norm(), 0.0, 1e-12);
}

TEST(ManoeuvrePlanTest, TurnChangesCourseByRateTimesDuration) {
  ManoeuvrePlan plan(Eigen::Vector3d(0, 0, 0), 0.5);
  plan.add(TurnSegment{10.0, 0.1});
  EXPECT_NEAR(plan.at(10.0).eta_n.z(), 1.0, 1e-12);
  EXPECT_NEAR(plan.at(10.0).eta_dot_n.head<2>().norm(), 0.5, 1e-12);
  // Radius U / r = 5 m about (0, 5).
  EXPECT_NEAR((plan.at(7.0).eta_n.head<2>() - Eigen::Vector2d(0, 5)).norm(), 5.0, 1e-9);
}

TEST(ManoeuvrePlanTest, RejectsBadSegments) {
  ManoeuvrePlan plan(Eigen::Vector3d::Zero(), 0.0);
  EXPECT_THROW(plan.add(StraightSegment{-1.0, std::nullopt}), std::invalid_argument);
  EXPECT_THROW(plan.add(SineSegment{10.0, 0.0, 1.0, 0.1, 0.0}), std::invalid_argument);
  EXPECT_THROW(plan.add(SpeedChangeSegment{10.0, std::nan("")}), std::invalid_argument);
}

TEST(LeaderAutopilotTest, TracksTheMixedPlan) {
  const model::VesselModel ship(model::cybership_iii());
  const ManoeuvrePlan plan = mixed_plan();
  const LeaderAutopilot pilot(ship, plan, AutopilotGains{}, std::nullopt);
  model::VesselState s;
  s.eta_n = plan.at(0).eta_n;
  s.nu_b << plan.at(0).eta_dot_n.head<2>().norm(), 0, 0;
  double worst = 0.0;
  const double dt = 0.01;
  for (int i = 0; i < 25000; ++i) {
    const double t = i * dt;
    const Eigen::Vector3d tau = pilot.thrust_b(t, s.eta_n, s.eta_dot_n());
    s = model::step_rk4(ship, s, tau, Eigen::Vector3d::Zero(), model::OceanCurrent{}, t, dt);
    worst = std::max(worst, (s.eta_n.head<2>() - plan.at(t + dt).eta_n.head<2>()).norm());
  }
  // The worst lag follows the stop at the hold (a 0.2 m/s speed step): for a critically damped
  // error with natural frequency w_n = 0.5 rad/s the peak is dv / (e w_n) = 0.147 m.
  EXPECT_LT(worst, 1.05 * 0.2 / (std::exp(1.0) * 0.5));
  EXPECT_LT((s.eta_n.head<2>() - plan.at(250.0).eta_n.head<2>()).norm(), 1e-3);
}

}  // namespace
}  // namespace alongside::control
