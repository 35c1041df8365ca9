// Property tests of the two-link arm (thesis (2.40)-(2.45), P3), joint and operational space.
#include "common/model/two_link_arm.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <ostream>
#include <random>
#include <string>
#include <vector>

namespace alongside::model {
namespace {

constexpr int kTrials = 200;
constexpr double kPi = std::numbers::pi;

struct ArmCase {
  std::string name;
  TwoLinkArmParameters params;
  Elbow elbow;
};

void PrintTo(const ArmCase& c, std::ostream* os) { *os << c.name; }

TwoLinkArmParameters with_friction(TwoLinkArmParameters p, double f_v) {
  p.viscous_friction_n_m_s = f_v;
  p.name += "_friction";
  return p;
}

std::vector<ArmCase> arm_cases() {
  return {{"leader_elbow_down", thesis_leader_arm(), Elbow::kDown},
          {"leader_elbow_up", thesis_leader_arm(), Elbow::kUp},
          {"follower_elbow_down", thesis_follower_arm(), Elbow::kDown},
          {"follower_elbow_up", thesis_follower_arm(), Elbow::kUp},
          {"leader_friction_elbow_down", with_friction(thesis_leader_arm(), 10.0), Elbow::kDown}};
}

// Random joint angles on the case's elbow branch, |sin q2| >= sin(0.3).
Eigen::Vector2d random_q(std::mt19937_64& rng, Elbow elbow) {
  std::uniform_real_distribution<double> q1(-kPi, kPi);
  std::uniform_real_distribution<double> q2(0.3, kPi - 0.3);
  const double sign = elbow == Elbow::kDown ? 1.0 : -1.0;
  return {q1(rng), sign * q2(rng)};
}

Eigen::Vector2d random_vec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng)};
}

double max_abs_symmetric_part(const Eigen::Matrix2d& n) {
  return (n + n.transpose()).cwiseAbs().maxCoeff();
}

class TwoLinkArmTest : public ::testing::TestWithParam<ArmCase> {
 protected:
  TwoLinkArmModel model() const { return TwoLinkArmModel(GetParam().params, GetParam().elbow); }
};

TEST_P(TwoLinkArmTest, JacobianMatchesFiniteDifferenceOfForwardKinematics) {
  const TwoLinkArmModel m = model();
  std::mt19937_64 rng(1);
  const double h = 1e-6;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector2d q = random_q(rng, GetParam().elbow);
    Eigen::Matrix2d fd;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d dq = h * Eigen::Vector2d::Unit(k);
      fd.col(k) = (m.forward_kinematics(q + dq) - m.forward_kinematics(q - dq)) / (2.0 * h);
    }
    EXPECT_TRUE(m.jacobian(q).isApprox(fd, 1e-8)) << m.jacobian(q) << "\nvs\n" << fd;
    EXPECT_NEAR(m.jacobian(q).determinant(), m.jacobian_determinant(q), 1e-12);
  }
}

TEST_P(TwoLinkArmTest, JacobianRateMatchesFiniteDifferenceAlongTheMotion) {
  const TwoLinkArmModel m = model();
  std::mt19937_64 rng(2);
  const double h = 1e-6;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector2d q = random_q(rng, GetParam().elbow);
    const Eigen::Vector2d q_dot = random_vec(rng, 2.0);
    const Eigen::Matrix2d fd = (m.jacobian(q + h * q_dot) - m.jacobian(q - h * q_dot)) / (2.0 * h);
    EXPECT_LT((m.jacobian_rate(q, q_dot) - fd).cwiseAbs().maxCoeff(), 1e-8) << fd;
  }
}

TEST_P(TwoLinkArmTest, InverseKinematicsRoundTrip) {
  const TwoLinkArmModel m = model();
  const Elbow other = GetParam().elbow == Elbow::kDown ? Elbow::kUp : Elbow::kDown;
  std::mt19937_64 rng(3);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector2d q = random_q(rng, GetParam().elbow);
    const Eigen::Vector2d x = m.forward_kinematics(q);
    const Eigen::Vector2d q_back = m.inverse_kinematics(x);
    EXPECT_NEAR(q_back.y(), q.y(), 1e-9);
    EXPECT_NEAR(std::remainder(q_back.x() - q.x(), 2.0 * kPi), 0.0, 1e-9);
    EXPECT_GE(q_back.x(), -kPi);
    EXPECT_LT(q_back.x(), kPi);
    // The other branch reaches the same point with the mirrored elbow.
    const Eigen::Vector2d q_other = m.inverse_kinematics(x, other);
    EXPECT_NEAR(q_other.y(), -q.y(), 1e-9);
    EXPECT_TRUE(m.forward_kinematics(q_other).isApprox(x, 1e-12));
  }
}

TEST_P(TwoLinkArmTest, InverseKinematicsRejectsPointsOutOfReach) {
  const TwoLinkArmModel m = model();
  const double reach = GetParam().params.a1_m + GetParam().params.a2_m;
  EXPECT_THROW(m.inverse_kinematics(Eigen::Vector2d(reach + 1e-6, 0.0)), std::domain_error);
  EXPECT_THROW(m.inverse_kinematics(Eigen::Vector2d(std::nan(""), 0.0)), std::domain_error);
  // The boundary itself is reachable (stretched arm, q2 = 0).
  EXPECT_NEAR(m.inverse_kinematics(Eigen::Vector2d(0.0, reach)).y(), 0.0, 1e-6);
}

TEST(TwoLinkArmKinematicsTest, UnequalLinksHaveAnInnerBoundary) {
  TwoLinkArmParameters p = thesis_leader_arm();
  p.a2_m = 0.6;
  const TwoLinkArmModel m(p);
  EXPECT_THROW(m.inverse_kinematics(Eigen::Vector2d(0.3, 0.0)), std::domain_error);
  EXPECT_NO_THROW(m.inverse_kinematics(Eigen::Vector2d(0.5, 0.0)));
  try {
    m.inverse_kinematics(Eigen::Vector2d(0.3, 0.0));
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("x = [0.3, 0]"), std::string::npos) << e.what();
  }
}

TEST_P(TwoLinkArmTest, JointInertiaIsSymmetricPositiveDefinite) {
  const TwoLinkArmModel m = model();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> any(-10.0, 10.0);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector2d q(any(rng), any(rng));  // including singular configurations
    const Eigen::Matrix2d b = m.joint_inertia(q);
    EXPECT_EQ(b(0, 1), b(1, 0));
    EXPECT_EQ(Eigen::LLT<Eigen::Matrix2d>(b).info(), Eigen::Success) << b;
  }
}

TEST(TwoLinkArmInertiaTest, ThesisLeaderMatchesHandComputedValues) {
  // q2 = 0: b11 = 10 + 50 0.25 + 100^2 0.01 + 10 + 50 (1 + 0.25 + 1) + 0.01 + 5 1 = 250.01,
  // b12 = 10 + 50 (0.25 + 0.5) + 100 0.01 = 48.5, b22 = 10 + 50 0.25 + 100 = 122.5 (kg m^2).
  const TwoLinkArmModel m(thesis_leader_arm());
  const Eigen::Matrix2d b0 = m.joint_inertia(Eigen::Vector2d(0.4, 0.0));
  EXPECT_NEAR(b0(0, 0), 250.01, 1e-12);
  EXPECT_NEAR(b0(0, 1), 48.5, 1e-12);
  EXPECT_NEAR(b0(1, 1), 122.5, 1e-12);
  // q2 = pi/2: the c2 terms vanish.
  const Eigen::Matrix2d b90 = m.joint_inertia(Eigen::Vector2d(0.0, kPi / 2));
  EXPECT_NEAR(b90(0, 0), 200.01, 1e-9);
  EXPECT_NEAR(b90(0, 1), 23.5, 1e-9);
}

TEST_P(TwoLinkArmTest, JointInertiaRateMinusTwoCoriolisIsSkewSymmetric) {
  const TwoLinkArmModel m = model();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> any(-10.0, 10.0);
  const double h = 1e-6;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector2d q(any(rng), any(rng));
    const Eigen::Vector2d q_dot = random_vec(rng, 3.0);
    const Eigen::Matrix2d b_dot =
        (m.joint_inertia(q + h * q_dot) - m.joint_inertia(q - h * q_dot)) / (2.0 * h);
    const Eigen::Matrix2d n = b_dot - 2.0 * m.joint_coriolis(q, q_dot);
    EXPECT_LT(max_abs_symmetric_part(n), 1e-6 * (1.0 + n.norm())) << n;
  }
}

TEST_P(TwoLinkArmTest, OperationalInertiaRateMinusTwoCoriolisIsSkewSymmetric) {
  // P3 in operational space, M*_dot by a central difference along x_dot (each M* by inverse
  // kinematics on the model's branch), away from singularities.
  const TwoLinkArmModel m = model();
  std::mt19937_64 rng(6);
  const double h = 1e-7;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector2d x = m.forward_kinematics(random_q(rng, GetParam().elbow));
    const Eigen::Vector2d x_dot = random_vec(rng, 0.5);
    const Eigen::Matrix2d m_dot = (m.inertia(x + h * x_dot) - m.inertia(x - h * x_dot)) / (2.0 * h);
    const Eigen::Matrix2d n = m_dot - 2.0 * m.coriolis(x, x_dot);
    EXPECT_LT(max_abs_symmetric_part(n), 1e-5 * (1.0 + n.norm())) << n;
    const Eigen::Matrix2d m_star = m.inertia(x);
    EXPECT_LT(std::abs(m_star(0, 1) - m_star(1, 0)), 1e-9 * m_star.norm());
    EXPECT_EQ(Eigen::LLT<Eigen::Matrix2d>(m_star).info(), Eigen::Success);
  }
}

TEST_P(TwoLinkArmTest, OperationalAndJointDynamicsAgree) {
  // x_ddot from M* x_ddot + (C* + D*) x_dot + g* = J^-T tau_q equals J q_ddot + J_dot q_dot.
  const TwoLinkArmModel m = model();
  std::mt19937_64 rng(7);
  for (int i = 0; i < kTrials; ++i) {
    const ArmState s{random_q(rng, GetParam().elbow), random_vec(rng, 1.5)};
    const Eigen::Vector2d tau_q = random_vec(rng, 500.0);
    const Eigen::Vector2d x = end_effector_position_m(m, s);
    const Eigen::Vector2d x_dot = end_effector_velocity_m_s(m, s);
    const Eigen::Vector2d tau_star = m.generalized_from_actuator(x, tau_q);
    const Eigen::Vector2d x_ddot_joint = end_effector_acceleration_m_s2(m, s, tau_q);
    const Eigen::Vector2d x_ddot_task =
        m.inertia(x).inverse() *
        (tau_star - m.coriolis(x, x_dot) * x_dot - m.damping(x, x_dot) * x_dot - m.gravity(x));
    const double scale = 1.0 + x_ddot_joint.norm();
    EXPECT_LT((x_ddot_task - x_ddot_joint).norm(), 1e-9 * scale)
        << x_ddot_task.transpose() << " vs " << x_ddot_joint.transpose();
    // The fast paths, Terms and the joint-state Terms agree with the matrices.
    EXPECT_LT((m.acceleration(x, x_dot, tau_star) - x_ddot_joint).norm(), 1e-9 * scale);
    const auto t = m.terms(x, x_dot);
    const auto tj = m.terms_at_joint_state(s.q_rad, s.q_dot_rad_s);
    const Eigen::Matrix2d cd = m.coriolis(x, x_dot) + m.damping(x, x_dot);
    EXPECT_TRUE(t.inertia.isApprox(m.inertia(x), 1e-10));
    EXPECT_TRUE((t.inertia * t.inertia_inverse).isApprox(Eigen::Matrix2d::Identity(), 1e-10));
    EXPECT_LT((t.coriolis_damping - cd).norm(), 1e-9 * (1.0 + cd.norm()));
    EXPECT_TRUE(t.gravity.isZero());
    EXPECT_TRUE(tj.inertia.isApprox(t.inertia, 1e-9));
    EXPECT_TRUE(tj.inertia_inverse.isApprox(t.inertia_inverse, 1e-9));
    EXPECT_LT((tj.coriolis_damping - t.coriolis_damping).norm(), 1e-8 * (1.0 + cd.norm()));
    EXPECT_TRUE(m.inertia_times(x, tau_star).isApprox(m.inertia(x) * tau_star, 1e-10));
    EXPECT_TRUE(m.inertia_inverse_times(x, tau_star).isApprox(t.inertia_inverse * tau_star, 1e-10));
    EXPECT_LT((m.coriolis_damping_times(x, x_dot, x_dot) - cd * x_dot).norm(),
              1e-9 * (1.0 + (cd * x_dot).norm()));
    EXPECT_TRUE(m.actuator_from_generalized(x, tau_star).isApprox(tau_q, 1e-10));
    EXPECT_TRUE(m.actuator_from_generalized(x, tau_star)
                    .isApprox(m.jacobian(s.q_rad).transpose() * tau_star, 1e-12));
  }
}

TEST_P(TwoLinkArmTest, ArmStateFromTaskRoundTrip) {
  const TwoLinkArmModel m = model();
  std::mt19937_64 rng(8);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector2d x = m.forward_kinematics(random_q(rng, GetParam().elbow));
    const Eigen::Vector2d x_dot = random_vec(rng, 0.5);
    const ArmState s = arm_state_from_task(m, x, x_dot);
    EXPECT_TRUE(end_effector_position_m(m, s).isApprox(x, 1e-12));
    EXPECT_LT((end_effector_velocity_m_s(m, s) - x_dot).norm(), 1e-12);
  }
}

TEST_P(TwoLinkArmTest, PowerBalanceHoldsWithNoTorque) {
  // dT/dt = -q_dot^T F_v q_dot (C does no work; g = 0), along an RK4 trajectory.
  const TwoLinkArmModel m = model();
  const double f_v = GetParam().params.viscous_friction_n_m_s;
  ArmState s{Eigen::Vector2d(0.3, 1.0), Eigen::Vector2d(0.5, -0.8)};
  const double dt = 1e-3;
  for (int i = 0; i < 2000; ++i) {
    const double e0 = m.kinetic_energy(s.q_rad, s.q_dot_rad_s);
    const double p0 = -f_v * s.q_dot_rad_s.squaredNorm();
    const ArmState next = step_rk4(m, s, Eigen::Vector2d::Zero(), dt);
    const double p1 = -f_v * next.q_dot_rad_s.squaredNorm();
    const double e1 = m.kinetic_energy(next.q_rad, next.q_dot_rad_s);
    EXPECT_NEAR((e1 - e0) / dt, 0.5 * (p0 + p1), 1e-5 * (1.0 + std::abs(p0)));
    s = next;
  }
}

INSTANTIATE_TEST_SUITE_P(ThesisArms, TwoLinkArmTest, ::testing::ValuesIn(arm_cases()),
                         [](const auto& p) { return p.param.name; });

TEST(TwoLinkArmEnergyTest, ConservedWithNoFrictionAndNoTorque) {
  // Lossless thesis arms, RK4 at 1 ms for 10 s, passing through the singular configurations
  // (joint space is regular there): relative energy drift < 1e-6.
  for (const TwoLinkArmParameters& p : {thesis_leader_arm(), thesis_follower_arm()}) {
    const TwoLinkArmModel m(p);
    ArmState s{Eigen::Vector2d(0.3, 1.0), Eigen::Vector2d(1.5, -2.5)};
    const double e_start = m.kinetic_energy(s.q_rad, s.q_dot_rad_s);
    double worst = 0.0;
    for (int i = 0; i < 10000; ++i) {
      s = step_rk4(m, s, Eigen::Vector2d::Zero(), 1e-3);
      worst = std::max(worst, std::abs(m.kinetic_energy(s.q_rad, s.q_dot_rad_s) / e_start - 1.0));
    }
    EXPECT_LT(worst, 1e-6) << p.name;
    EXPECT_GT(std::abs(s.q_rad.y() - 1.0), 1.0) << "the elbow should have moved";
  }
}

TEST(TwoLinkArmEnergyTest, DecaysMonotonicallyWithFriction) {
  const TwoLinkArmModel m(with_friction(thesis_leader_arm(), 10.0));
  ArmState s{Eigen::Vector2d(0.3, 1.0), Eigen::Vector2d(1.5, -2.5)};
  const double e_start = m.kinetic_energy(s.q_rad, s.q_dot_rad_s);
  double e_prev = e_start;
  for (int i = 0; i < 60000; ++i) {
    s = step_rk4(m, s, Eigen::Vector2d::Zero(), 1e-3);
    const double e = m.kinetic_energy(s.q_rad, s.q_dot_rad_s);
    ASSERT_LT(e, e_prev) << "step " << i;
    e_prev = e;
  }
  // Slowest mode ~ F_v / max eig B: exp(-2 * 10 / 260 * 60) ~ 1e-2.
  EXPECT_LT(e_prev, 0.05 * e_start);
}

TEST(TwoLinkArmSingularityTest, ThrowsNamingTheConfiguration) {
  const TwoLinkArmModel m(thesis_leader_arm());
  const Eigen::Vector2d stretched(0.25, 0.0);
  EXPECT_THROW(m.check_nonsingular(stretched), std::domain_error);
  EXPECT_THROW(m.terms_at_joint_state(stretched, Eigen::Vector2d::Zero()), std::domain_error);
  EXPECT_THROW(m.check_nonsingular(Eigen::Vector2d(0.0, kPi)), std::domain_error);
  EXPECT_NO_THROW(m.check_nonsingular(Eigen::Vector2d(0.0, 0.01)));  // det = 0.01 m^2
  try {
    m.check_nonsingular(stretched);
    FAIL() << "no throw";
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("q = [0.25, 0]"), std::string::npos) << e.what();
  }
  // Operational-space calls at the workspace boundary (stretched) and at the base (folded).
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(2.0, 0.0), Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.0, 2.0 - 1e-9)}) {
    EXPECT_THROW(m.inertia(x), std::domain_error) << x.transpose();
    EXPECT_THROW(m.terms(x, Eigen::Vector2d::Zero()), std::domain_error) << x.transpose();
    EXPECT_THROW(m.actuator_from_generalized(x, Eigen::Vector2d::Ones()), std::domain_error);
    EXPECT_THROW(arm_state_from_task(m, x), std::domain_error);
  }
  // A tighter guard moves the boundary.
  const TwoLinkArmModel strict(thesis_leader_arm(), Elbow::kDown, 0.1);
  EXPECT_THROW(strict.check_nonsingular(Eigen::Vector2d(0.0, 0.05)), std::domain_error);
}

TEST(TwoLinkArmParametersTest, ThesisFactories) {
  const TwoLinkArmParameters l = thesis_leader_arm();
  const TwoLinkArmParameters f = thesis_follower_arm();
  EXPECT_EQ(l.a1_m, 1.0);
  EXPECT_EQ(l.a2_m, 1.0);
  EXPECT_EQ(f.a1_m, 1.2);
  EXPECT_EQ(f.a2_m, 1.2);
  for (const TwoLinkArmParameters& p : {l, f}) {
    EXPECT_EQ(p.l1_m, 0.5);
    EXPECT_EQ(p.l2_m, 0.5);
    EXPECT_EQ(p.link_mass_kg, 50.0);
    EXPECT_EQ(p.link_inertia_kg_m2, 10.0);
    EXPECT_EQ(p.gear_ratio, 100.0);
    EXPECT_EQ(p.motor_mass_kg, 5.0);
    EXPECT_EQ(p.motor_inertia_kg_m2, 0.01);
    EXPECT_EQ(p.viscous_friction_n_m_s, 0.0);
  }
  EXPECT_NE(l.name, f.name);
}

TEST(TwoLinkArmParametersTest, RejectsNonPhysicalParametersNamingThem) {
  struct Bad {
    const char* parameter;
    void (*mutate)(TwoLinkArmParameters&);
  };
  const Bad cases[] = {
      {"a1_m", [](TwoLinkArmParameters& p) { p.a1_m = 0.0; }},
      {"a2_m", [](TwoLinkArmParameters& p) { p.a2_m = -1.0; }},
      {"l2_m", [](TwoLinkArmParameters& p) { p.l2_m = std::nan(""); }},
      {"link_mass_kg", [](TwoLinkArmParameters& p) { p.link_mass_kg = -5.0; }},
      {"gear_ratio", [](TwoLinkArmParameters& p) { p.gear_ratio = 0.0; }},
      {"motor_inertia_kg_m2", [](TwoLinkArmParameters& p) { p.motor_inertia_kg_m2 = -1.0; }},
      {"viscous_friction_n_m_s", [](TwoLinkArmParameters& p) { p.viscous_friction_n_m_s = -1.0; }},
      {"not positive definite",
       [](TwoLinkArmParameters& p) {
         p.link_mass_kg = 0.0;
         p.link_inertia_kg_m2 = 0.0;
         p.motor_inertia_kg_m2 = 0.0;
       }},
  };
  for (const Bad& b : cases) {
    TwoLinkArmParameters p = thesis_leader_arm();
    b.mutate(p);
    try {
      TwoLinkArmModel m(p);
      ADD_FAILURE() << b.parameter << ": no throw";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(b.parameter), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(TwoLinkArmModel(thesis_leader_arm(), Elbow::kDown, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace alongside::model
