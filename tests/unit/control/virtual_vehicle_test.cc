#include "common/control/virtual_vehicle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "common/control/measurement_front_end.h"
#include "common/model/vessel.h"

namespace alongside::control {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d diag(double a, double b, double c) { return Eigen::Vector3d(a, b, c).asDiagonal(); }

VirtualVehicleGains<3> t52_gains() {
  VirtualVehicleGains<3> g;
  g.kp = diag(140, 280, 70);
  g.kd = diag(100, 100, 50);
  g.l1 = diag(1, 2, 2);
  g.l2 = diag(0.55, 0.55, 0.55);
  g.lambda = diag(0.1, 0.1, 0.1);
  g.a = diag(11.9, 11.9, 10.2);
  g.b = diag(11.9, 11.9, 10.2);
  return g;
}

std::shared_ptr<const model::EulerLagrangeModel<3>> cs2() {
  return std::make_shared<const model::VesselModel>(model::cybership_ii());
}

class VirtualVehicleFeedbacks : public ::testing::TestWithParam<VirtualVehicleFeedback> {};

TEST_P(VirtualVehicleFeedbacks, EquilibriumGivesZeroThrust) {
  VirtualVehicle law(cs2(), t52_gains(), GetParam(), false, {1.0, kPi / 2, 0.0},
                     Eigen::Vector3d(0.0, 1.0, 0.0));
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  m.follower_eta_n << 0.0, 1.0, 0.0;
  m.follower_eta_dot_n = Eigen::Vector3d::Zero();
  for (int k = 0; k < 100; ++k) {
    const CoordinationCommand c = law.step(m, 0.01);
    EXPECT_LT(c.tau_b.norm(), 1e-12);
  }
}

TEST_P(VirtualVehicleFeedbacks, VirtualVehicleConvergesOnAConstantVelocityLeader) {
  // The follower is held on station (measured at the reference); the virtual vehicle (a
  // type-2 kinematic loop) converges onto the moving reference and its velocity estimates the
  // leader's.
  VirtualVehicle law(cs2(), t52_gains(), GetParam(), false, {1.0, kPi / 2, 0.0},
                     Eigen::Vector3d(-1.0, 0.0, 0.2));
  CoordinationCommand c;
  for (int k = 0; k < 12000; ++k) {
    const double t = 0.01 * k;
    CoordinationMeasurements m;
    m.t_s = t;
    m.leader_eta_n = Eigen::Vector3d(0.2 * t, 0.0, 0.0);
    m.follower_eta_n = Eigen::Vector3d(0.2 * t, 1.0, 0.0);
    m.follower_eta_dot_n = Eigen::Vector3d(0.2, 0.0, 0.0);
    c = law.step(m, 0.01);
  }
  EXPECT_NEAR(c.estimates.x_dot_r_hat_n.x(), 0.2, 1e-4);
  EXPECT_LT(c.estimates.e_hat_n.norm(), 1e-4);  // e_v = x_v - x_r
  EXPECT_EQ(law.scheme(), "virtual_vehicle");
}

TEST_P(VirtualVehicleFeedbacks, NoThrustUntilTheFirstLeaderReport) {
  VirtualVehicle law(cs2(), t52_gains(), GetParam(), false, {}, Eigen::Vector3d::Zero());
  CoordinationMeasurements m;
  m.follower_eta_n << 3.0, 4.0, 0.5;
  m.follower_eta_dot_n = Eigen::Vector3d::Zero();
  EXPECT_EQ(law.step(m, 0.01).tau_b, Eigen::Vector3d::Zero());
}

INSTANTIATE_TEST_SUITE_P(VirtualVehicle, VirtualVehicleFeedbacks,
                         ::testing::Values(VirtualVehicleFeedback::kState,
                                           VirtualVehicleFeedback::kOutput),
                         [](const auto& p) {
                           return p.param == VirtualVehicleFeedback::kState ? "State" : "Output";
                         });

struct BadGain {
  const char* name;
  void (*mutate)(VirtualVehicleGains<3>&);
  VirtualVehicleFeedback feedback;
  const char* expect;
};

TEST(VirtualVehicleGainsTest, RefusesGainsThatBreakTheLawsConditions) {
  const BadGain cases[] = {
      {"kp negative", [](VirtualVehicleGains<3>& g) { g.kp(1, 1) = -1.0; },
       VirtualVehicleFeedback::kState, "kp"},
      {"l2 asymmetric", [](VirtualVehicleGains<3>& g) { g.l2(0, 1) = 0.1; },
       VirtualVehicleFeedback::kState, "l2"},
      {"lambda zero", [](VirtualVehicleGains<3>& g) { g.lambda.setZero(); },
       VirtualVehicleFeedback::kState, "lambda"},
      {"a not positive", [](VirtualVehicleGains<3>& g) { g.a(2, 2) = 0.0; },
       VirtualVehicleFeedback::kOutput, "a"},
      {"b not diagonal", [](VirtualVehicleGains<3>& g) { g.b(0, 1) = g.b(1, 0) = 0.5; },
       VirtualVehicleFeedback::kOutput, "b"},
  };
  for (const BadGain& c : cases) {
    VirtualVehicleGains<3> g = t52_gains();
    c.mutate(g);
    try {
      VirtualVehicle law(cs2(), g, c.feedback, false, {}, Eigen::Vector3d::Zero());
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("gain ") + c.expect), std::string::npos)
          << c.name << ": " << e.what();
    }
  }
}

// --- Dynamic synchronization (4.80) in the front end ---------------------------------------

TEST(DynamicSyncTest, ApproachStartsAtTheFollowerAndGlidesWithoutOvershoot) {
  MeasurementFrontEnd fe({1.0, kPi / 2, 0.0});
  fe.enable_dynamic_sync({0.77, Eigen::Vector3d::Constant(0.2)});
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();  // still leader; reference at (0, 1)
  m.follower_eta_n << -8.0, 1.0, 0.0;        // 8 m astern of it
  double overshoot = 0.0, prev = -8.0, max_step = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const auto p = fe.process(m, 0.01, false);
    ASSERT_TRUE(p.x_r_n);
    if (k == 0) {
      EXPECT_NEAR(p.x_r_n->x(), -8.0, 1e-12);  // starts at the follower
    }
    overshoot = std::max(overshoot, p.x_r_n->x());
    max_step = std::max(max_step, std::abs(p.x_r_n->x() - prev));
    prev = p.x_r_n->x();
  }
  EXPECT_NEAR(prev, 0.0, 1e-3);      // arrived after 100 s
  EXPECT_LT(overshoot, 0.05 * 8.0);  // under 5 % of the offset
  EXPECT_LT(max_step, 0.01);         // no jumps: under 1 m/s (a step is 8 m at once)
}

TEST(DynamicSyncTest, OffsetChangeIsContinuous) {
  MeasurementFrontEnd fe({1.0, kPi / 2, 0.0});
  fe.enable_dynamic_sync({0.77, Eigen::Vector3d::Constant(0.2)});
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  m.follower_eta_n << 0.0, 1.0, 0.0;
  Eigen::Vector3d last = *fe.process(m, 0.01, false).x_r_n;
  fe.set_reference({3.0, kPi / 2, 0.0});
  const Eigen::Vector3d next = *fe.process(m, 0.01, false).x_r_n;
  EXPECT_LT((next - last).norm(), 1e-6);
  for (int k = 0; k < 10000; ++k) last = *fe.process(m, 0.01, false).x_r_n;
  EXPECT_LT((last - Eigen::Vector3d(0.0, 3.0, 0.0)).norm(), 1e-3);
}

TEST(DynamicSyncTest, WithoutShapingAnOffsetChangeIsAStep) {
  MeasurementFrontEnd fe({1.0, kPi / 2, 0.0});
  CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  fe.process(m, 0.01, false);
  fe.set_reference({3.0, kPi / 2, 0.0});
  EXPECT_NEAR(fe.process(m, 0.01, false).x_r_n->y(), 3.0, 1e-12);
}

TEST(DynamicSyncTest, RefusesBadParameters) {
  MeasurementFrontEnd fe({1.0, 0.0, 0.0});
  EXPECT_THROW(fe.enable_dynamic_sync({0.0, Eigen::Vector3d::Constant(0.2)}),
               std::invalid_argument);
  EXPECT_THROW(fe.enable_dynamic_sync({0.77, Eigen::Vector3d(0.2, -0.1, 0.2)}),
               std::invalid_argument);
}

TEST(MinimumSeparationTest, ChangeUnderTheMinimumIsRefusedNotClamped) {
  MeasurementFrontEnd fe({3.0, kPi / 2, 0.0});
  fe.set_min_separation(2.0);
  try {
    fe.set_reference({1.5, kPi / 2, 0.0});
    FAIL() << "accepted a 1.5 m station under the 2 m minimum";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("minimum separation"), std::string::npos);
  }
  EXPECT_DOUBLE_EQ(fe.reference().distance_m, 3.0);  // unchanged
  EXPECT_NO_THROW(fe.set_reference({2.0, kPi / 2, 0.0}));
  EXPECT_THROW(fe.set_min_separation(2.5), std::invalid_argument);
}

}  // namespace
}  // namespace alongside::control
