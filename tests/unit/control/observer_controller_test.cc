#include "common/control/observer_controller.h"

#include <gtest/gtest.h>

#include <cmath>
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
