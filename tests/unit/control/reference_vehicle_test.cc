#include "common/control/reference_vehicle.h"

#include <gtest/gtest.h>

#include <numbers>

namespace alongside::control {
namespace {

constexpr double kPi = std::numbers::pi;

struct Case {
  const char* name;
  Eigen::Vector3d leader;
  ReferenceOffset offset;
  Eigen::Vector3d expected;
};

TEST(ReferencePoseTest, Table) {
  const Case cases[] = {
      {"starboard of a north-going leader", {0, 0, 0}, {1.0, kPi / 2, 0}, {0, 1, 0}},
      {"port of a north-going leader", {0, 0, 0}, {1.0, -kPi / 2, 0}, {0, -1, 0}},
      {"ahead", {5, 5, 0}, {2.0, 0, 0}, {7, 5, 0}},
      {"starboard of an east-going leader is south",
       {0, 0, kPi / 2},
       {3.0, kPi / 2, 0},
       {-3, 0, kPi / 2}},
      {"heading offset", {0, 0, 1.0}, {0.0, 0.0, 0.25}, {0, 0, 1.25}},
      {"the leader itself", {1, 2, 3}, {0.0, 0.0, 0.0}, {1, 2, 3}},
  };
  for (const Case& c : cases) {
    EXPECT_TRUE(reference_pose(c.leader, c.offset).isApprox(c.expected, 1e-12) ||
                (reference_pose(c.leader, c.offset) - c.expected).norm() < 1e-12)
        << c.name << ": " << reference_pose(c.leader, c.offset).transpose();
  }
}

TEST(ReferenceVelocityTest, MatchesFiniteDifferences) {
  // Leader on a curved path: eta(t) = [t + sin t, 0.5 t^2, 0.3 t + 0.2 sin 2t].
  const ReferenceOffset off{2.0, 1.1, 0.1};
  const auto eta = [](double t) {
    return Eigen::Vector3d(t + std::sin(t), 0.5 * t * t, 0.3 * t + 0.2 * std::sin(2 * t));
  };
  const auto eta_dot = [](double t) {
    return Eigen::Vector3d(1 + std::cos(t), t, 0.3 + 0.4 * std::cos(2 * t));
  };
  const auto eta_ddot = [](double t) {
    return Eigen::Vector3d(-std::sin(t), 1.0, -0.8 * std::sin(2 * t));
  };
  const double h = 1e-5;
  for (double t : {0.0, 0.7, 2.3}) {
    const Eigen::Vector3d fd_v =
        (reference_pose(eta(t + h), off) - reference_pose(eta(t - h), off)) / (2 * h);
    EXPECT_TRUE(reference_velocity(eta(t), eta_dot(t), off).isApprox(fd_v, 1e-7));
    const Eigen::Vector3d fd_a = (reference_velocity(eta(t + h), eta_dot(t + h), off) -
                                  reference_velocity(eta(t - h), eta_dot(t - h), off)) /
                                 (2 * h);
    EXPECT_TRUE(reference_acceleration(eta(t), eta_dot(t), eta_ddot(t), off).isApprox(fd_a, 1e-6));
  }
}

}  // namespace
}  // namespace alongside::control
