// Property tests of the vessel model identities (thesis (2.48)-(2.52), P3).
#include "common/model/vessel.h"

#include <gtest/gtest.h>

#include <random>

#include "common/model/plant.h"
#include "common/model/rotation.h"

namespace alongside::model {
namespace {

constexpr int kTrials = 200;

Eigen::Vector3d random_vec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

class VesselModelTest : public ::testing::TestWithParam<VesselParameters> {};

TEST(RotationTest, IsOrthonormalWithUnitDeterminant) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> psi(-20.0, 20.0);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Matrix3d r = rotation_nb(psi(rng));
    EXPECT_TRUE((r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-14));
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
  }
}

TEST(RotationTest, DerivativeIsRTimesS) {
  // R_dot = R S(r): compare with a central difference along psi = r t.
  const double psi = 0.7, r = 0.3, h = 1e-6;
  const Eigen::Matrix3d r_dot = (rotation_nb(psi + r * h) - rotation_nb(psi - r * h)) / (2 * h);
  EXPECT_TRUE(r_dot.isApprox(rotation_nb(psi) * skew_yaw(r), 1e-8));
}

TEST_P(VesselModelTest, CoriolisBodyIsSkewSymmetric) {
  const VesselModel m(GetParam());
  std::mt19937_64 rng(2);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Matrix3d c = m.coriolis_b(random_vec(rng, 2.0));
    EXPECT_TRUE((c + c.transpose()).isZero(1e-12)) << c;
  }
}

TEST_P(VesselModelTest, InertiaRateMinusTwoCoriolisIsSkewSymmetricInNed) {
  // P3: d/dt M*(x) - 2 C*(x, x_dot) is skew-symmetric, on random states.
  const VesselModel m(GetParam());
  std::mt19937_64 rng(3);
  for (int i = 0; i < kTrials; ++i) {
    Eigen::Vector3d x = random_vec(rng, 10.0);
    const Eigen::Vector3d x_dot = random_vec(rng, 2.0);
    const double h = 1e-6;
    const Eigen::Matrix3d m_dot = (m.inertia(x + h * x_dot) - m.inertia(x - h * x_dot)) / (2.0 * h);
    const Eigen::Matrix3d n = m_dot - 2.0 * m.coriolis(x, x_dot);
    EXPECT_LT((n + n.transpose()).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + n.norm())) << n;
  }
}

TEST_P(VesselModelTest, NedAndBodyFormsAgree) {
  // x_ddot from M* x_ddot + C* x_dot + D* x_dot = R tau_b equals d/dt (R nu) = R (nu_dot + S nu).
  const VesselModel m(GetParam());
  std::mt19937_64 rng(4);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector3d eta = random_vec(rng, 10.0);
    const Eigen::Vector3d nu = random_vec(rng, 1.5);
    const Eigen::Vector3d tau_b = random_vec(rng, 5.0);
    const Eigen::Matrix3d r = rotation_nb(eta.z());
    const Eigen::Vector3d x_dot = r * nu;
    const Eigen::Vector3d tau_n = r * tau_b;
    const Eigen::Vector3d x_ddot_ned =
        m.inertia(eta).inverse() *
        (tau_n - m.coriolis(eta, x_dot) * x_dot - m.damping(eta, x_dot) * x_dot);
    const Eigen::Vector3d x_ddot_body =
        r * (m.body_acceleration(nu, tau_b) + skew_yaw(nu.z()) * nu);
    EXPECT_TRUE(x_ddot_ned.isApprox(x_ddot_body, 1e-10))
        << x_ddot_ned.transpose() << " vs " << x_ddot_body.transpose();
    // The matrix-free fast paths and Terms agree with the matrices.
    EXPECT_TRUE(m.acceleration(eta, x_dot, tau_n).isApprox(x_ddot_ned, 1e-10));
    const auto t = m.terms(eta, x_dot);
    EXPECT_TRUE(t.inertia.isApprox(m.inertia(eta), 1e-12));
    EXPECT_TRUE((t.inertia * t.inertia_inverse).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    EXPECT_TRUE(t.coriolis_damping.isApprox(m.coriolis(eta, x_dot) + m.damping(eta, x_dot), 1e-12));
    EXPECT_TRUE(m.inertia_times(eta, tau_n).isApprox(m.inertia(eta) * tau_n, 1e-12));
    EXPECT_TRUE(m.actuator_from_generalized(eta, tau_n).isApprox(tau_b, 1e-12));
  }
}

TEST_P(VesselModelTest, PowerBalanceHoldsWithNoThrust) {
  // dE/dt = -nu^T D(nu) nu (C does no work): check along an RK4 trajectory with no thrust.
  const VesselModel m(GetParam());
  VesselState s;
  s.nu_b << 0.8, -0.3, 0.4;
  const double dt = 1e-3;
  for (int i = 0; i < 2000; ++i) {
    const double e0 = m.kinetic_energy(s.nu_b);
    const double power = -s.nu_b.dot(m.damping_b(s.nu_b) * s.nu_b);
    const VesselState next =
        step_rk4(m, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), OceanCurrent{}, 0.0, dt);
    const double power_next = -next.nu_b.dot(m.damping_b(next.nu_b) * next.nu_b);
    const double e1 = m.kinetic_energy(next.nu_b);
    EXPECT_NEAR((e1 - e0) / dt, 0.5 * (power + power_next), 1e-5 * (1.0 + std::abs(power)));
    s = next;
  }
}

TEST_P(VesselModelTest, EnergyDecaysWithNoThrust) {
  // Energy falls from any of these states to under 1 % within 120 s. (Cybership II's D_L alone
  // is not dissipative, coordination.md 8b, so monotone decay is only asserted where
  // nu^T D nu > 0.)
  const VesselModel m(GetParam());
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    VesselState s;
    s.nu_b = random_vec(rng, 1.0);
    const double e_start = m.kinetic_energy(s.nu_b);
    for (int i = 0; i < 12000; ++i) {
      const double e0 = m.kinetic_energy(s.nu_b);
      const bool dissipative_here = s.nu_b.dot(m.damping_b(s.nu_b) * s.nu_b) > 1e-9;
      s = step_rk4(m, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), OceanCurrent{}, 0.0,
                   0.01);
      if (dissipative_here) {
        EXPECT_LE(m.kinetic_energy(s.nu_b), e0 * (1.0 + 1e-9));
      }
    }
    EXPECT_LT(m.kinetic_energy(s.nu_b), 0.01 * e_start);
  }
}

INSTANTIATE_TEST_SUITE_P(Cyberships, VesselModelTest,
                         ::testing::Values(cybership_ii(), cybership_iii()),
                         [](const auto& p) { return p.param.name; });

TEST(VesselModelErrorsTest, ScalesEveryParameterAndDropsNonlinearDamping) {
  const VesselParameters p = with_model_errors(cybership_ii(), 1.5, false);
  EXPECT_DOUBLE_EQ(p.mass_b(1, 2), 1.5 * 1.0115);
  EXPECT_DOUBLE_EQ(p.linear_damping_b(1, 2), 1.5 * 7.25);
  EXPECT_DOUBLE_EQ(p.nonlinear.y_v, 1.5 * 36.5);
  const VesselParameters q = with_model_errors(cybership_ii(), 1.0, true);
  const VesselModel m(q);
  EXPECT_TRUE(m.damping_b(Eigen::Vector3d(1, 1, 1)).isApprox(q.linear_damping_b));
  EXPECT_THROW(with_model_errors(cybership_ii(), 0.0, false), std::invalid_argument);
}

TEST(VesselModelErrorsTest, RejectsAsymmetricMass) {
  VesselParameters p = cybership_ii();
  p.mass_b(2, 1) = 3.0;
  EXPECT_THROW(VesselModel{p}, std::invalid_argument);
}

TEST(SaturateTest, ClipsEachAxisAndReports) {
  Eigen::Vector3d tau(3.0, -0.5, -7.0);
  EXPECT_TRUE(saturate(tau, ThrustLimits{2.0, 1.5, 1.5}));
  EXPECT_EQ(tau, Eigen::Vector3d(2.0, -0.5, -1.5));
  Eigen::Vector3d inside(1.0, 1.0, 1.0);
  EXPECT_FALSE(saturate(inside, ThrustLimits{2.0, 1.5, 1.5}));
}

TEST(PlantTest, CurrentDrivesAStillShipDownstream) {
  // With no thrust, a ship in a steady current drifts until its relative velocity vanishes.
  const VesselModel m(cybership_iii());
  OceanCurrent current;
  current.signal_n.mean << 0.0, 0.2, 0.0;
  VesselState s;
  for (int i = 0; i < 60000; ++i) {
    s = step_rk4(m, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), current, i * 0.01, 0.01);
  }
  EXPECT_NEAR(s.eta_dot_n().x(), 0.0, 1e-3);
  EXPECT_NEAR(s.eta_dot_n().y(), 0.2, 1e-3);
}

}  // namespace
}  // namespace alongside::model
