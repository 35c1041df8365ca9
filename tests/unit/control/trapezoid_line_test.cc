// Trapezoidal line (leader motion of the thesis's manipulator example, Sec. 4.4.4) and the
// leader arm's operational-space computed-torque controller.
#include "common/control/trapezoid_line.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

namespace alongside::control {
namespace {

struct LineCase {
  std::string name;
  Eigen::Vector2d p0, p1;
  double duration_s;
  double fraction;
  double expected_peak_speed_m_s;  // L / (T - t_c)
};

void PrintTo(const LineCase& c, std::ostream* os) { *os << c.name; }

std::vector<LineCase> line_cases() {
  const double thesis_length = std::sqrt(0.1 * 0.1 + 0.8 * 0.8);
  return {
      {"thesis_default", {0.2, 0.2}, {0.1, -0.6}, 25.0, 1.0 / 3.0, 1.5 * thesis_length / 25.0},
      {"thesis_triangular", {0.2, 0.2}, {0.1, -0.6}, 25.0, 0.5, 2.0 * thesis_length / 25.0},
      {"short_ramps", {-1.0, 0.5}, {2.0, 4.5}, 4.0, 0.1, 5.0 / 3.6},
  };
}

class TrapezoidalLineTest : public ::testing::TestWithParam<LineCase> {
 protected:
  TrapezoidalLine line() const {
    const LineCase& c = GetParam();
    return TrapezoidalLine(c.p0, c.p1, c.duration_s, c.fraction);
  }
};

TEST_P(TrapezoidalLineTest, StartsAndEndsAtRestOnTheEndpoints) {
  const TrapezoidalLine l = line();
  const LineCase& c = GetParam();
  for (const double t : {-1.0, 0.0}) {
    const TrajectoryPoint2 p = l.at(t);
    EXPECT_TRUE(p.position_m.isApprox(c.p0, 1e-15));
    EXPECT_TRUE(p.velocity_m_s.isZero());
  }
  for (const double t : {c.duration_s, c.duration_s + 10.0}) {
    const TrajectoryPoint2 p = l.at(t);
    EXPECT_EQ(p.position_m, c.p1);
    EXPECT_TRUE(p.velocity_m_s.isZero());
    EXPECT_TRUE(p.acceleration_m_s2.isZero());
  }
  // Approaching T from below: position -> p1, velocity -> 0.
  const TrajectoryPoint2 before = l.at(c.duration_s - 1e-9);
  EXPECT_LT((before.position_m - c.p1).norm(), 1e-12);
  EXPECT_LT(before.velocity_m_s.norm(), 1e-6);
}

TEST_P(TrapezoidalLineTest, PositionAndVelocityAreContinuousAtTheSwitches) {
  const TrapezoidalLine l = line();
  const double t_c = l.acceleration_time_s();
  const double big_t = l.duration_s();
  const double eps = 1e-9;
  for (const double t : {0.0, t_c, big_t - t_c, big_t}) {
    const TrajectoryPoint2 a = l.at(t - eps);
    const TrajectoryPoint2 b = l.at(t + eps);
    EXPECT_LT((a.position_m - b.position_m).norm(), 1e-8) << "t = " << t;
    EXPECT_LT((a.velocity_m_s - b.velocity_m_s).norm(), 1e-6) << "t = " << t;
  }
}

TEST_P(TrapezoidalLineTest, DerivativesMatchFiniteDifferences) {
  const TrapezoidalLine l = line();
  const double t_c = l.acceleration_time_s();
  const double big_t = l.duration_s();
  const double h = 1e-5;
  for (int i = 1; i < 400; ++i) {
    const double t = -1.0 + (big_t + 2.0) * i / 400.0;
    // Skip the acceleration steps.
    bool near_switch = false;
    for (const double s : {0.0, t_c, big_t - t_c, big_t}) near_switch |= std::abs(t - s) < 2 * h;
    if (near_switch) continue;
    const TrajectoryPoint2 p = l.at(t), lo = l.at(t - h), hi = l.at(t + h);
    const Eigen::Vector2d v_fd = (hi.position_m - lo.position_m) / (2 * h);
    const Eigen::Vector2d a_fd = (hi.velocity_m_s - lo.velocity_m_s) / (2 * h);
    EXPECT_LT((p.velocity_m_s - v_fd).norm(), 1e-8 * (1.0 + v_fd.norm())) << "t = " << t;
    EXPECT_LT((p.acceleration_m_s2 - a_fd).norm(), 1e-6 * (1.0 + a_fd.norm())) << "t = " << t;
  }
}

TEST_P(TrapezoidalLineTest, PeakSpeedAndAccelerationAreAsDocumented) {
  const TrapezoidalLine l = line();
  const LineCase& c = GetParam();
  const double length = (c.p1 - c.p0).norm();
  EXPECT_NEAR(l.length_m(), length, 1e-15);
  EXPECT_NEAR(l.peak_speed_m_s(), c.expected_peak_speed_m_s, 1e-12);
  const double t_c = c.fraction * c.duration_s;
  EXPECT_NEAR(l.acceleration_m_s2(), length / (t_c * (c.duration_s - t_c)), 1e-12);
  double max_speed = 0.0, max_accel = 0.0;
  const Eigen::Vector2d u = (c.p1 - c.p0) / length;
  double s_prev = -1.0;
  for (int i = 0; i <= 10000; ++i) {
    const double t = c.duration_s * i / 10000.0;
    const TrajectoryPoint2 p = l.at(t);
    max_speed = std::max(max_speed, p.velocity_m_s.norm());
    max_accel = std::max(max_accel, p.acceleration_m_s2.norm());
    // On the segment, moving forward along u.
    const Eigen::Vector2d d = p.position_m - c.p0;
    EXPECT_NEAR(d.x() * u.y() - d.y() * u.x(), 0.0, 1e-12);
    const double s = d.dot(u);
    EXPECT_GE(s, s_prev - 1e-15);
    EXPECT_LE(s, length + 1e-12);
    EXPECT_GE(p.velocity_m_s.dot(u), -1e-15);
    s_prev = s;
  }
  EXPECT_NEAR(max_speed, c.expected_peak_speed_m_s, 1e-12);
  EXPECT_NEAR(max_accel, l.acceleration_m_s2(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Profiles, TrapezoidalLineTest, ::testing::ValuesIn(line_cases()),
                         [](const auto& p) { return p.param.name; });

TEST(TrapezoidalLineThesisTest, ThesisLine) {
  const TrapezoidalLine l = thesis_manipulator_line();
  EXPECT_EQ(l.start_m(), Eigen::Vector2d(0.2, 0.2));
  EXPECT_EQ(l.end_m(), Eigen::Vector2d(0.1, -0.6));
  EXPECT_EQ(l.duration_s(), 25.0);
  EXPECT_NEAR(l.acceleration_time_s(), 25.0 / 3.0, 1e-12);
  EXPECT_NEAR(l.peak_speed_m_s(), 0.0483735, 1e-6);
  EXPECT_LT(l.peak_speed_m_s(), 1.0);  // the thesis's speed limit
  // Halfway in time is halfway along the (symmetric) profile.
  EXPECT_TRUE(l.at(12.5).position_m.isApprox(Eigen::Vector2d(0.15, -0.2), 1e-12));
}

TEST(TrapezoidalLineThesisTest, CoincidentEndpointsStayAtRest) {
  const TrapezoidalLine l(Eigen::Vector2d(1.0, 2.0), Eigen::Vector2d(1.0, 2.0), 3.0);
  for (const double t : {-1.0, 0.5, 1.5, 2.9, 4.0}) {
    EXPECT_EQ(l.at(t).position_m, Eigen::Vector2d(1.0, 2.0));
    EXPECT_TRUE(l.at(t).velocity_m_s.isZero());
  }
}

TEST(TrapezoidalLineThesisTest, RejectsBadArgumentsNamingThem) {
  const Eigen::Vector2d a(0.0, 0.0), b(1.0, 0.0);
  const auto message = [](auto make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message([&] { TrapezoidalLine(a, b, 0.0); }).find("duration_s"), std::string::npos);
  EXPECT_NE(message([&] { TrapezoidalLine(a, b, -2.0); }).find("-2"), std::string::npos);
  EXPECT_NE(message([&] { TrapezoidalLine(a, b, 1.0, 0.0); }).find("acceleration_fraction"),
            std::string::npos);
  EXPECT_NE(message([&] { TrapezoidalLine(a, b, 1.0, 0.6); }).find("0.6"), std::string::npos);
  EXPECT_NE(
      message([&] { TrapezoidalLine(Eigen::Vector2d(std::nan(""), 0.0), b, 1.0); }).find("p0_m"),
      std::string::npos);
}

// --- ArmTrackingController ---

struct TrackingCase {
  std::string name;
  model::TwoLinkArmParameters params;
  model::Elbow elbow;
};

void PrintTo(const TrackingCase& c, std::ostream* os) { *os << c.name; }

std::vector<TrackingCase> tracking_cases() {
  model::TwoLinkArmParameters lossy = model::thesis_leader_arm();
  lossy.viscous_friction_n_m_s = 10.0;  // k_r^2 F_m with the thesis's F_m = 0.001 N m s/rad
  return {{"leader_elbow_down", model::thesis_leader_arm(), model::Elbow::kDown},
          {"leader_elbow_up", model::thesis_leader_arm(), model::Elbow::kUp},
          {"leader_with_friction", lossy, model::Elbow::kDown},
          {"follower_geometry", model::thesis_follower_arm(), model::Elbow::kDown}};
}

class ArmTrackingTest : public ::testing::TestWithParam<TrackingCase> {};

// Closed loop at 1 kHz, torque held over each step; returns the largest |x - x_d| for t >= 5 s.
double worst_error_after_5_s(const model::TwoLinkArmModel& arm, const model::ArmState& start,
                             const TrapezoidalLine& line, double t_end_s) {
  const ArmTrackingController controller(arm);
  const double dt = 1e-3;
  model::ArmState s = start;
  double worst = 0.0;
  const int steps = static_cast<int>(std::lround(t_end_s / dt));
  for (int i = 0; i <= steps; ++i) {
    const double t = i * dt;
    const TrajectoryPoint2 d = line.at(t);
    if (t >= 5.0) {
      worst = std::max(worst, (model::end_effector_position_m(arm, s) - d.position_m).norm());
    }
    s = model::step_rk4(arm, s, controller.joint_torque_nm(s, d), dt);
  }
  return worst;
}

TEST_P(ArmTrackingTest, TracksTheThesisLineWithinOneMillimetreFromAnOnLineStart) {
  const model::TwoLinkArmModel arm(GetParam().params, GetParam().elbow);
  const TrapezoidalLine line = thesis_manipulator_line();
  const model::ArmState start = model::arm_state_from_task(arm, line.start_m());
  const double worst = worst_error_after_5_s(arm, start, line, 30.0);
  EXPECT_LT(worst, 1e-3);
  RecordProperty("worst_error_m", std::to_string(worst));
}

TEST_P(ArmTrackingTest, ConvergesFromTheThesisOffLineStart) {
  // Thesis Sec. 4.4.4: the leader starts at x_m(0) = [0.7, 0.2] m, at rest.
  const model::TwoLinkArmModel arm(GetParam().params, GetParam().elbow);
  const TrapezoidalLine line = thesis_manipulator_line();
  const model::ArmState start = model::arm_state_from_task(arm, Eigen::Vector2d(0.7, 0.2));
  EXPECT_LT(worst_error_after_5_s(arm, start, line, 30.0), 1e-3);
}

TEST_P(ArmTrackingTest, ClosedLoopAccelerationIsTheCommandedOne) {
  // Exact model: x_ddot = x_ddot_d - K_d e_dot - K_p e, and the two entry points agree.
  const model::TwoLinkArmModel arm(GetParam().params, GetParam().elbow);
  const ArmTrackingGains gains;
  const ArmTrackingController controller(arm, gains);
  const TrapezoidalLine line = thesis_manipulator_line();
  for (const double t : {1.0, 10.0, 20.0}) {
    const TrajectoryPoint2 d = line.at(t);
    const model::ArmState s = model::arm_state_from_task(
        arm, d.position_m + Eigen::Vector2d(0.05, -0.03), Eigen::Vector2d(0.1, 0.2));
    const Eigen::Vector2d x = model::end_effector_position_m(arm, s);
    const Eigen::Vector2d x_dot = model::end_effector_velocity_m_s(arm, s);
    const Eigen::Vector2d tau_q = controller.joint_torque_nm(s, d);
    const Eigen::Vector2d expected = d.acceleration_m_s2 - gains.kd_1_s * (x_dot - d.velocity_m_s) -
                                     gains.kp_1_s2 * (x - d.position_m);
    EXPECT_LT((model::end_effector_acceleration_m_s2(arm, s, tau_q) - expected).norm(), 1e-9);
    const Eigen::Vector2d tau_star = controller.task_force_n(x, x_dot, d);
    EXPECT_LT((arm.actuator_from_generalized(x, tau_star) - tau_q).norm(),
              1e-9 * (1.0 + tau_q.norm()));
  }
}

INSTANTIATE_TEST_SUITE_P(ThesisArms, ArmTrackingTest, ::testing::ValuesIn(tracking_cases()),
                         [](const auto& p) { return p.param.name; });

TEST(ArmTrackingControllerTest, RejectsGainsThatAreNotSymmetricPositiveDefinite) {
  const model::TwoLinkArmModel arm(model::thesis_leader_arm());
  ArmTrackingGains negative;
  negative.kp_1_s2 = -Eigen::Matrix2d::Identity();
  EXPECT_THROW(ArmTrackingController(arm, negative), std::invalid_argument);
  ArmTrackingGains asymmetric;
  asymmetric.kd_1_s(0, 1) = 1.0;
  try {
    ArmTrackingController c(arm, asymmetric);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kd_1_s"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(ArmTrackingController(arm, ArmTrackingGains{}));
}

}  // namespace
}  // namespace alongside::control
