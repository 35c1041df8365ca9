#include "common/control/observer_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>

#include "common/model/angles.h"
#include "common/model/vessel.h"

namespace alongside::control {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d diag(double a, double b, double c) { return Eigen::Vector3d(a, b, c).asDiagonal(); }

ObserverControllerGains t51_gains() {
  ObserverControllerGains g;
  g.kp = diag(20, 50, 20);
  g.kd = diag(10, 20, 20);
  g.l1 = diag(4, 4, 2);
  g.l2 = diag(41, 41, 21);
  g.lambda = diag(0.1, 0.1, 0.1);
  return g;
}

std::shared_ptr<const model::EulerLagrangeModel<3>> cs2(bool linear_only = false) {
  return std::make_shared<const model::VesselModel>(
      model::with_model_errors(model::cybership_ii(), 1.0, linear_only));
}

std::unique_ptr<CoordinationLaw> make(bool state_feedback, const EstimatorInitialState& init,
                                      const ReferenceOffset& off = {1.0, kPi / 2, 0.0}) {
  if (state_feedback) {
    return std::make_unique<ObserverControllerStateFeedback>(cs2(), t51_gains(), off, init);
  }
  return std::make_unique<ObserverControllerOutputFeedback>(cs2(true), t51_gains(), off, init);
}

class BothFeedbacks : public ::testing::TestWithParam<bool> {};

TEST_P(BothFeedbacks, EquilibriumGivesZeroThrust) {
  // Leader still at the origin heading north, follower exactly on the reference (1 m
  // starboard) and the observer initialised there: the law commands nothing.
  EstimatorInitialState init;
  init.follower_pose_guess_n << 0.0, 1.0, 0.0;
  auto law = make(GetParam(), init);
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  m.follower_eta_n << 0.0, 1.0, 0.0;
  m.follower_eta_dot_n = Eigen::Vector3d::Zero();
  for (int k = 0; k < 100; ++k) {
    m.t_s = 0.01 * k;
    const CoordinationCommand c = law->step(m, 0.01);
    EXPECT_LT(c.tau_b.norm(), 1e-12);
    EXPECT_LT(c.estimates.e_n.norm(), 1e-12);
  }
}

TEST_P(BothFeedbacks, HeadingWrapDoesNotKickTheController) {
  // The leader's compass heading crosses north (359 deg -> 1 deg) while the follower is on
  // station: the thrust must stay continuous and small.
  const double deg = kPi / 180.0;
  EstimatorInitialState init;
  const auto leader_at = [&](double psi) { return Eigen::Vector3d(0.0, 0.0, psi); };
  const ReferenceOffset off{0.0, 0.0, 0.0};
  init.follower_pose_guess_n = leader_at(358.0 * deg);
  auto law = make(GetParam(), init, off);
  double worst = 0.0;
  for (int k = 0; k <= 40; ++k) {
    const double psi = (358.0 + 0.1 * k) * deg;  // through 360
    CoordinationMeasurements m;
    m.t_s = 0.01 * k;
    m.leader_eta_n = leader_at(model::wrap_to_pi(psi));
    m.follower_eta_n = leader_at(std::fmod(psi, 2 * kPi));  // follower reports in [0, 2 pi)
    m.follower_eta_dot_n = Eigen::Vector3d(0.0, 0.0, 0.1 * deg / 0.01);
    const CoordinationCommand c = law->step(m, 0.01);
    worst = std::max(worst, c.tau_b.cwiseAbs().maxCoeff());
    EXPECT_LT(std::abs(c.estimates.e_n.z()), 1e-9) << "k = " << k;
  }
  EXPECT_LT(worst, 5.0);  // a 358 deg error would command hundreds of N m
}

TEST_P(BothFeedbacks, NoThrustUntilTheFirstLeaderReport) {
  auto law = make(GetParam(), {});
  CoordinationMeasurements m;
  m.follower_eta_n << 3.0, 4.0, 0.5;
  m.follower_eta_dot_n = Eigen::Vector3d::Zero();
  const CoordinationCommand c = law->step(m, 0.01);
  EXPECT_EQ(c.tau_b, Eigen::Vector3d::Zero());
  EXPECT_FALSE(c.estimates.leader_fresh);
}

TEST_P(BothFeedbacks, MissingLeaderReportMeansZeroInnovation) {
  EstimatorInitialState init;
  init.follower_pose_guess_n << -2.0, 2.0, 0.3;
  auto law = make(GetParam(), init);
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d(0.0, 0.0, 0.2);
  m.follower_eta_n << -1.0, 1.0, 0.1;
  m.follower_eta_dot_n = Eigen::Vector3d::Zero();
  law->step(m, 0.01);
  m.leader_eta_n.reset();
  const CoordinationCommand c = law->step(m, 0.01);
  EXPECT_FALSE(c.estimates.leader_fresh);
  EXPECT_LT(c.estimates.e_tilde_n.norm(), 1e-12);
  EXPECT_TRUE(c.tau_b.allFinite());
}

TEST_P(BothFeedbacks, RejectsNonFiniteInputNamingTheField) {
  auto law = make(GetParam(), {});
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d(0.0, std::nan(""), 0.0);
  m.follower_eta_dot_n = Eigen::Vector3d::Zero();
  try {
    law->step(m, 0.01);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("leader_eta_n[1]"), std::string::npos) << e.what();
  }
  m.leader_eta_n = Eigen::Vector3d::Zero();
  EXPECT_THROW(law->step(m, 0.0), std::invalid_argument);
  EXPECT_THROW(law->step(m, std::nan("")), std::invalid_argument);
}

TEST_P(BothFeedbacks, RestartFromMeasurementsStartsOnTheActualOffsetWithoutAThrustStep) {
  // A follower joining a fleet under way (issue 5 re-entry): the leader steams north at
  // 0.2 m/s; the follower is 2 m behind its station (1 m starboard), with the leader's
  // velocity. A cold start (the scenario's estimator guess at the origin, at rest) kicks the
  // thrust; restart_from_measurements() starts the observer on the measured state and the
  // reference on the actual offset, then glides it to the station (Sec. 4.5).
  const Eigen::Vector3d v_m(0.2, 0.0, 0.0);
  auto run = [&](bool restart, double& first_max, double& error_after) {
    EstimatorInitialState init;  // the origin, at rest
    auto law = make(GetParam(), init);
    if (restart) law->restart_from_measurements();
    first_max = 0.0;
    Eigen::Vector3d x(8.0, 1.0, 0.0);  // 2 m behind the station at 10 m north
    for (int k = 0; k <= 200; ++k) {
      const double t = 0.01 * k;
      CoordinationMeasurements m;
      m.t_s = t;
      m.leader_eta_n = Eigen::Vector3d(10.0 + 0.2 * t, 0.0, 0.0);
      m.reported.leader_eta_dot_n = v_m;
      m.follower_eta_n = x;
      m.follower_eta_dot_n = v_m;
      m.reported.follower_eta_dot_n = v_m;
      const CoordinationCommand c = law->step(m, 0.01);
      if (!c.tau_b.allFinite()) {  // the cold start can blow up: as bad as it gets
        first_max = std::numeric_limits<double>::infinity();
        break;
      }
      if (t <= 1.0) first_max = std::max(first_max, c.tau_b.cwiseAbs().maxCoeff());
      if (k == 0 && restart) {
        EXPECT_LT(c.estimates.e_n.norm(), 1e-12) << "the shaped reference starts at x";
        EXPECT_LT((c.estimates.x_dot_r_hat_n - v_m).norm(), 1e-9)
            << "the leader velocity estimate starts at the reported one";
      }
      x += v_m * 0.01;  // only the law's first response is judged (2 s; no plant here)
    }
    error_after = 0.0;
  };
  double cold = 0.0, warm = 0.0, unused = 0.0;
  run(false, cold, unused);
  run(true, warm, unused);
  std::cout << "[ restart  ] max |tau| in the first second: cold " << cold << ", warm " << warm
            << "\n";
  // The cold start: the observer's transient from the origin, and the full 2 m error at once.
  // The warm one: the glide asks for the first millimetres of the 2 m only.
  EXPECT_GT(cold, 20.0);
  EXPECT_LT(warm, 0.05 * cold) << "cold " << cold << " N, warm " << warm << " N";
}

TEST(FrontEnd, ReentryGlideReachesTheStationAndSwitchesItselfOff) {
  MeasurementFrontEnd fe(ReferenceOffset{1.0, kPi / 2, 0.0});
  fe.restart_sync_from_actual(DynamicSyncParams{});
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  m.follower_eta_n = Eigen::Vector3d(-2.0, 1.0, 0.0);  // 2 m behind the station
  MeasurementFrontEnd::Processed first = fe.process(m, 0.01, false);
  ASSERT_TRUE(first.x_r_n);
  EXPECT_LT((*first.x_r_n - m.follower_eta_n).norm(), 1e-12);
  EXPECT_TRUE(fe.reentry_glide_active());
  double overshoot_m = 0.0;  // past the station, along the approach (north)
  int k = 1;
  for (; k < 100000 && fe.reentry_glide_active(); ++k) {
    m.t_s = 0.01 * k;
    const MeasurementFrontEnd::Processed p = fe.process(m, 0.01, false);
    overshoot_m = std::max(overshoot_m, p.x_r_n->x());
  }
  EXPECT_FALSE(fe.reentry_glide_active()) << "glide still on after " << 0.01 * k << " s";
  EXPECT_FALSE(fe.dynamic_sync_enabled());
  EXPECT_LT(0.01 * k, 120.0);
  // (4.80) with lambda = 0.77 is slightly underdamped: a few per cent of the 2 m at most.
  EXPECT_LT(overshoot_m, 0.1) << "the shaped reference overshot the station";
  const MeasurementFrontEnd::Processed last = fe.process(m, 0.01, false);
  EXPECT_LT((*last.x_r_n - Eigen::Vector3d(0.0, 1.0, 0.0)).norm(), 1e-12);
}

TEST(FrontEnd, ReentryGlideTurnsWithTheLeaderAndNeverCutsAcrossIt) {
  // The leader turns to port at 0.05 rad/s at 0.2 m/s; the follower starts 3.4 m behind
  // its station 1 m abeam to starboard. In the leader's frame the shaped reference runs
  // straight up the starboard side; held in NED it would swing across the leader (measured
  // without the leader frame: to port of it).
  MeasurementFrontEnd fe(ReferenceOffset{1.0, kPi / 2, 0.0});
  fe.restart_sync_from_actual(DynamicSyncParams{});
  const double r = -0.05, u = 0.2;
  auto leader_at = [&](double t) {
    const double psi = r * t;  // a circle of radius u / r = 4 m
    return Eigen::Vector3d((u / r) * std::sin(psi), (u / r) * (1.0 - std::cos(psi)), psi);
  };
  double min_across = 1e9;
  Eigen::Vector3d x = leader_at(0.0) + Eigen::Vector3d(-3.4, 1.0, 0.0);
  for (int k = 0; k < 6000; ++k) {
    const double t = 0.01 * k;
    CoordinationMeasurements m;
    m.t_s = t;
    m.leader_eta_n = leader_at(t);
    m.follower_eta_n = x;
    const MeasurementFrontEnd::Processed p = fe.process(m, 0.01, false);
    ASSERT_TRUE(p.x_r_n);
    // The shaped reference in the leader's frame: its across (starboard) coordinate.
    const Eigen::Vector3d d = *p.x_r_n - *m.leader_eta_n;
    const double c = std::cos(m.leader_eta_n->z()), s = std::sin(m.leader_eta_n->z());
    min_across = std::min(min_across, -s * d.x() + c * d.y());
    x = *p.x_r_n;  // a follower on the shaped reference
  }
  EXPECT_GT(min_across, 0.95) << "the glide came within " << min_across << " m across";
}

INSTANTIATE_TEST_SUITE_P(ObserverController, BothFeedbacks, ::testing::Values(true, false),
                         [](const auto& p) { return p.param ? "State" : "Output"; });

TEST(ObserverControllerStateFeedbackTest, RequiresFollowerVelocity) {
  auto law = make(true, {});
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  EXPECT_THROW(law->step(m, 0.01), std::invalid_argument);
}

TEST(ObserverControllerGainsTest, RejectsGainsThatAreNotSpdNamingThem) {
  ObserverControllerGains g = t51_gains();
  g.kd(0, 0) = -1.0;
  try {
    ObserverControllerStateFeedback law(cs2(), g, {}, {});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kd"), std::string::npos) << e.what();
  }
  g = t51_gains();
  g.l2(0, 1) = 1.0;  // not symmetric
  EXPECT_THROW(ObserverControllerOutputFeedback(cs2(true), g, {}, {}), std::invalid_argument);
}

TEST(ObserverControllerStateFeedbackTest, EstimatesAConstantLeaderVelocity) {
  // Leader moves north at 0.2 m/s; the follower is held on station (its measured state is the
  // reference): the observer's leader-velocity estimate converges to 0.2 m/s.
  ObserverControllerStateFeedback law(cs2(), t51_gains(), {1.0, kPi / 2, 0.0}, {});
  CoordinationCommand c;
  for (int k = 0; k < 6000; ++k) {
    const double t = 0.01 * k;
    CoordinationMeasurements m;
    m.t_s = t;
    m.leader_eta_n = Eigen::Vector3d(0.2 * t, 0.0, 0.0);
    m.follower_eta_n = Eigen::Vector3d(0.2 * t, 1.0, 0.0);
    m.follower_eta_dot_n = Eigen::Vector3d(0.2, 0.0, 0.0);
    c = law.step(m, 0.01);
  }
  EXPECT_NEAR(c.estimates.x_dot_r_hat_n.x(), 0.2, 1e-3);
  EXPECT_NEAR(c.estimates.x_dot_r_hat_n.y(), 0.0, 1e-3);
  EXPECT_LT(c.estimates.e_tilde_n.norm(), 1e-4);
}

}  // namespace
}  // namespace alongside::control
