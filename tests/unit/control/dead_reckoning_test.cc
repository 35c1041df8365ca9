#include "common/control/dead_reckoning.h"

#include <gtest/gtest.h>

#include <numbers>

namespace alongside::control {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::int64_t kS = 1'000'000'000;  // ns per s

PoseSample sample(std::int64_t t_ns, const Eigen::Vector3d& eta) {
  PoseSample s;
  s.source_time_ns = t_ns;
  s.eta_n = eta;
  return s;
}

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const char* what) {
  EXPECT_LT((a - b).norm(), 1e-12) << what << ": " << a.transpose() << " vs " << b.transpose();
}

TEST(LeaderPoseAtTest, ReportedVelocityAndRateOfTurnFirst) {
  PoseSample s = sample(10 * kS, {100, 50, 0.5});
  s.ground_velocity_n = Eigen::Vector2d(1.0, -0.5);
  s.rate_of_turn_radps = 0.1;
  // The previous report says something else: the reported rates win ahead of the newest.
  const PoseSample p = sample(9 * kS, {0, 0, 0});
  expect_near(leader_pose_at(s, p, 12 * kS), {102, 49, 0.7}, "two reports");
  expect_near(leader_pose_at(s, std::nullopt, 12 * kS), {102, 49, 0.7}, "one report");
}

TEST(LeaderPoseAtTest, LinearFromTheTwoNewestWhereTheReportLacksARate) {
  const PoseSample p = sample(0, {0, 0, 2 * kPi - 0.1});  // heading 359.4 deg ...
  PoseSample s = sample(1 * kS, {1, 2, 0.1});             // ... to 5.7 deg: +0.2 rad/s
  expect_near(leader_pose_at(s, p, 2 * kS), {2, 4, 0.3}, "all from the difference");
  s.ground_velocity_n = Eigen::Vector2d(0.5, 0.5);
  expect_near(leader_pose_at(s, p, 3 * kS), {2, 3, 0.5}, "SOG/COG, heading from difference");
}

TEST(LeaderPoseAtTest, InterpolatesBeforeTheNewest) {
  const PoseSample p = sample(0, {0, 0, 0});
  PoseSample s = sample(2 * kS, {2, 4, 0.2});
  s.ground_velocity_n = Eigen::Vector2d(9, 9);  // not used behind the newest
  expect_near(leader_pose_at(s, p, 1 * kS), {1, 2, 0.1}, "halfway");
  expect_near(leader_pose_at(s, std::nullopt, 1 * kS), {2, 4, 0.2}, "one report: itself");
  // A "previous" that is not older is ignored.
  expect_near(leader_pose_at(s, sample(2 * kS, {7, 7, 7}), 3 * kS), {11, 13, 0.2}, "same time");
}

TEST(ExtrapolatedLeaderPoseTest, HorizonIsTheLargerOfTheLimitAndTwoIntervals) {
  const PoseSample p = sample(0, {0, 0, 0});
  const PoseSample s = sample(kS / 10, {0.1, 0, 0});  // 0.1 s interval, 1 m/s north
  // The default horizon (kDeadReckonHorizonS = 10 s) reaches through a whole coasting gap.
  ASSERT_TRUE(extrapolated_leader_pose(s, p, kS / 10 + 10 * kS));
  expect_near(*extrapolated_leader_pose(s, p, kS / 10 + 10 * kS), {10.1, 0, 0}, "at 10 s");
  EXPECT_FALSE(extrapolated_leader_pose(s, p, kS / 10 + 10 * kS + 1));
  // A short limit: two report intervals (0.2 s) still count.
  ASSERT_TRUE(extrapolated_leader_pose(s, p, 3 * kS / 10, 0.05));
  expect_near(*extrapolated_leader_pose(s, p, 3 * kS / 10, 0.05), {0.3, 0, 0}, "two intervals");
  EXPECT_FALSE(extrapolated_leader_pose(s, p, 3 * kS / 10 + 1, 0.05));
  // Long intervals (AIS at 6 s): two of them, 12 s, beyond a 10 s limit.
  const PoseSample q = sample(-6 * kS, {-6.0, 0, 0});
  const PoseSample r = sample(0, {0, 0, 0});
  EXPECT_TRUE(extrapolated_leader_pose(r, q, 12 * kS));
  EXPECT_FALSE(extrapolated_leader_pose(r, q, 12 * kS + 1));
}

TEST(ExtrapolatedLeaderPoseTest, SingleReportNeedsAGroundVelocity) {
  PoseSample s = sample(5 * kS, {1, 1, 1});
  EXPECT_FALSE(extrapolated_leader_pose(s, std::nullopt, 5 * kS + 1));
  s.ground_velocity_n = Eigen::Vector2d(1, 0);
  ASSERT_TRUE(extrapolated_leader_pose(s, std::nullopt, 6 * kS, 1.0));
  expect_near(*extrapolated_leader_pose(s, std::nullopt, 6 * kS, 1.0), {2, 1, 1}, "horizon 1 s");
  EXPECT_FALSE(extrapolated_leader_pose(s, std::nullopt, 6 * kS + 1, 1.0));
  EXPECT_TRUE(extrapolated_leader_pose(s, std::nullopt, 15 * kS));  // the default 10 s
  EXPECT_FALSE(extrapolated_leader_pose(s, std::nullopt, 15 * kS + 1));
}

TEST(LeaderPoseOnLastCourseTest, ContinuesTheDeadReckoningAndStopsTurningAtTheHorizon) {
  PoseSample s = sample(0, {0, 0, 0.5});
  s.ground_velocity_n = Eigen::Vector2d(0.2, 0.0);
  s.rate_of_turn_radps = 0.01;
  // Within the horizon: the dead reckoning itself.
  expect_near(leader_pose_on_last_course(s, std::nullopt, 2 * kS, 3.0),
              leader_pose_at(s, std::nullopt, 2 * kS), "inside");
  // Beyond: the position on along the ground velocity, the heading held at the horizon's.
  expect_near(leader_pose_on_last_course(s, std::nullopt, 10 * kS, 3.0), {2.0, 0.0, 0.53},
              "beyond");
  // Continuous at the horizon.
  const Eigen::Vector3d before = leader_pose_on_last_course(s, std::nullopt, 3 * kS - 1, 3.0);
  const Eigen::Vector3d after = leader_pose_on_last_course(s, std::nullopt, 3 * kS + 1, 3.0);
  EXPECT_LT((after - before).norm(), 1e-6);
}

TEST(OwnPoseAtTest, MeasuredVelocityElseDifferenceNeverBackwards) {
  PoseSample s = sample(1 * kS, {1, 1, 6.2});
  const PoseSample p = sample(0, {0, 0, 6.1});
  expect_near(own_pose_at(s, p, 3 * kS), {3, 3, 6.4}, "difference");
  expect_near(own_pose_at(s, std::nullopt, 3 * kS), {1, 1, 6.2}, "one fix: held");
  expect_near(own_pose_at(s, p, kS / 2), {1, 1, 6.2}, "before the fix: the fix");
  s.eta_dot_n = Eigen::Vector3d(0.5, 0, -0.1);
  s.ground_velocity_n = Eigen::Vector2d(9, 9);  // not used for the own ship
  expect_near(own_pose_at(s, p, 3 * kS), {2, 1, 6.0}, "measured velocity");
  // Heading across north, from the difference: 6.25 -> 0.05 rad is +0.0832 rad per s.
  const PoseSample a = sample(0, {0, 0, 6.25});
  const PoseSample b = sample(1 * kS, {0, 0, 0.05});
  EXPECT_NEAR(own_pose_at(b, a, 2 * kS).z(), 0.05 + (0.05 + 2 * kPi - 6.25), 1e-12);
}

}  // namespace
}  // namespace alongside::control
