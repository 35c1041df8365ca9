// Froude scaling of the vessel models (common/model/vessel.h, froude_scaled): similarity of a
// full-scale run with the model-scale one, and the figures of the scaled ships.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/model/plant.h"
#include "common/model/vessel.h"

namespace alongside::model {
namespace {

// A model-scale force history with every axis excited (N, N, N m).
Eigen::Vector3d model_thrust(double t_s) {
  return {1.2 + 0.6 * std::sin(0.3 * t_s), 0.5 * std::cos(0.2 * t_s),
          0.3 * std::sin(0.5 * t_s + 0.4)};
}

struct SimilarityCase {
  const char* name;
  VesselParameters params;
  double lambda;
  double rho;
};

class FroudeSimilarity : public ::testing::TestWithParam<SimilarityCase> {};

TEST_P(FroudeSimilarity, FullScaleRunIsTheModelRunScaled) {
  // Model: 60 s at 100 Hz RK4 under model_thrust. Full scale: the same number of steps of
  // dt sqrt(lambda) under tau_fs(t_fs) = [rho l^3 X, rho l^3 Y, rho l^4 N](t_fs / sqrt(l)),
  // from the scaled initial state. Then at every step eta_fs = [l N, l E, psi] and
  // nu_fs = [sqrt(l) u, sqrt(l) v, r / sqrt(l)] to rounding.
  const SimilarityCase& c = GetParam();
  const double l = c.lambda, sl = std::sqrt(c.lambda);
  const VesselModel small(c.params);
  const VesselModel full(froude_scaled(c.params, l, c.rho));
  const double dt = 0.01;
  VesselState s, f;
  s.eta_n << 1.0, -2.0, 0.3;
  s.nu_b << 0.25, -0.05, 0.03;
  f.eta_n << l * s.eta_n.x(), l * s.eta_n.y(), s.eta_n.z();
  f.nu_b << sl * s.nu_b.x(), sl * s.nu_b.y(), s.nu_b.z() / sl;
  const Eigen::Vector3d force_scale(c.rho * l * l * l, c.rho * l * l * l, c.rho * l * l * l * l);
  double worst_position = 0.0, worst_heading = 0.0, worst_velocity = 0.0;
  for (int k = 0; k < 6000; ++k) {
    const double t = k * dt;
    const double t_fs = k * dt * sl;
    s = step_rk4(small, s, model_thrust(t), Eigen::Vector3d::Zero(), OceanCurrent{}, t, dt);
    f = step_rk4(full, f, force_scale.cwiseProduct(model_thrust(t_fs / sl)),
                 Eigen::Vector3d::Zero(), OceanCurrent{}, t_fs, dt * sl);
    worst_position = std::max(worst_position, (f.eta_n.head<2>() / l - s.eta_n.head<2>()).norm());
    worst_heading = std::max(worst_heading, std::abs(f.eta_n.z() - s.eta_n.z()));
    const Eigen::Vector3d nu_back(f.nu_b.x() / sl, f.nu_b.y() / sl, f.nu_b.z() * sl);
    worst_velocity = std::max(worst_velocity, (nu_back - s.nu_b).norm());
  }
  // The run covers metres and radians (it is not a trivial one).
  EXPECT_GT(s.eta_n.head<2>().norm(), 2.0);
  EXPECT_GT(std::abs(s.eta_n.z() - 0.3), 0.2);
  EXPECT_LT(worst_position, 1e-9);
  EXPECT_LT(worst_heading, 1e-10);
  EXPECT_LT(worst_velocity, 1e-10);
}

INSTANTIATE_TEST_SUITE_P(Models, FroudeSimilarity,
                         ::testing::Values(SimilarityCase{"cs2_70", cybership_ii(), 70.0, 1.0},
                                           SimilarityCase{"cs2_70_sea", cybership_ii(), 70.0,
                                                          kSeaOverFreshWaterDensity},
                                           SimilarityCase{"cs3_70_sea", cybership_iii(), 70.0,
                                                          kSeaOverFreshWaterDensity},
                                           SimilarityCase{"cs2_12p5", cybership_ii(), 12.5, 1.0}),
                         [](const auto& test_info) { return std::string(test_info.param.name); });

TEST(FroudeScaling, ScalesEachEntryByItsDimensions) {
  const VesselParameters m = cybership_ii();
  const double l = 70.0, rho = kSeaOverFreshWaterDensity;
  const VesselParameters p = froude_scaled(m, l, rho);
  EXPECT_NEAR(p.length_m, 87.85, 1e-9);
  EXPECT_DOUBLE_EQ(p.beam_m, m.beam_m * l);
  EXPECT_NEAR(p.mass_b(0, 0) / (m.mass_b(0, 0) * rho * std::pow(l, 3)), 1.0, 1e-14);
  EXPECT_NEAR(p.mass_b(1, 2) / (m.mass_b(1, 2) * rho * std::pow(l, 4)), 1.0, 1e-14);
  EXPECT_NEAR(p.mass_b(2, 2) / (m.mass_b(2, 2) * rho * std::pow(l, 5)), 1.0, 1e-14);
  EXPECT_NEAR(p.linear_damping_b(0, 0) / (m.linear_damping_b(0, 0) * rho * std::pow(l, 2.5)), 1.0,
              1e-14);
  EXPECT_NEAR(p.linear_damping_b(1, 2) / (m.linear_damping_b(1, 2) * rho * std::pow(l, 3.5)), 1.0,
              1e-14);
  EXPECT_NEAR(p.linear_damping_b(2, 1) / (m.linear_damping_b(2, 1) * rho * std::pow(l, 3.5)), 1.0,
              1e-14);
  EXPECT_NEAR(p.linear_damping_b(2, 2) / (m.linear_damping_b(2, 2) * rho * std::pow(l, 4.5)), 1.0,
              1e-14);
  EXPECT_NEAR(p.nonlinear.x_uu / (m.nonlinear.x_uu * rho * std::pow(l, 1.5)), 1.0, 1e-14);
  EXPECT_NEAR(p.nonlinear.n_r_r / (m.nonlinear.n_r_r * rho * std::pow(l, 5)), 1.0, 1e-14);
  // Zeros stay zeros (m12, m13, D_L d12).
  EXPECT_EQ(p.mass_b(0, 1), 0.0);
  EXPECT_EQ(p.linear_damping_b(0, 1), 0.0);
  // The 88 m supply ship's thrust limits: 2 N -> 704 kN, 1.5 N -> 528 kN, 1.5 N m -> 36.9 MN m.
  EXPECT_NEAR(p.thrust_limits.surge_n, 2.0 * rho * std::pow(l, 3), 1e-6);
  EXPECT_NEAR(p.thrust_limits.surge_n, 703.1e3, 0.1e3);
  EXPECT_NEAR(p.thrust_limits.sway_n, 527.3e3, 0.1e3);
  EXPECT_NEAR(p.thrust_limits.yaw_nm, 36.91e6, 0.01e6);
  EXPECT_EQ(p.name, "cybership_ii@1:70");
}

TEST(FroudeScaling, UnitScaleIsTheIdentity) {
  const VesselParameters m = cybership_ii();
  const VesselParameters p = froude_scaled(m, 1.0, 1.0);
  EXPECT_EQ(p.mass_b, m.mass_b);
  EXPECT_EQ(p.linear_damping_b, m.linear_damping_b);
  EXPECT_EQ(p.name, m.name);
}

TEST(FroudeScaling, RejectsBadArgumentsNamingThem) {
  for (const double bad :
       {0.5, 0.0, -70.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    try {
      froude_scaled(cybership_ii(), bad);
      ADD_FAILURE() << "accepted lambda " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("lambda"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(froude_scaled(cybership_ii(), 70.0, 0.0), std::invalid_argument);
  EXPECT_THROW(froude_scaled(cybership_ii(), 70.0, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace alongside::model
