// control::ReportBlend (common/control/report_blend.h): off is the identity; a new report's
// jump is brought in over T by smoothstep, continuous in value and rate; a report during a
// blend starts from where the blend is; heading wraps; bad T is refused.

#include "common/control/report_blend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace alongside::control {
namespace {

TEST(ReportBlendTest, OffUsesTheNewReportAtOnce) {
  ReportBlend b(0.0);
  const Eigen::Vector3d p(1, 2, 0.3);
  EXPECT_EQ(b.step(0.0, p, Eigen::Vector3d(5, 5, 1)), p);
  EXPECT_EQ(b.last_offset_n(), Eigen::Vector3d::Zero());
}

TEST(ReportBlendTest, JumpIsBroughtInBySmoothstep) {
  // Old prediction 10 m north of the new report's: the pose starts at the old one, is half
  // way at T / 2, on the new one from T on, and its rate is continuous (zero extra rate at
  // both ends, 1.5 D / T in the middle).
  ReportBlend b(2.0);
  const double dt = 0.05;
  const Eigen::Vector3d d(10, 0, 0);
  Eigen::Vector3d prev;
  double max_rate = 0.0;
  for (int k = 0; k <= 60; ++k) {
    const double t = 100.0 + k * dt;
    const Eigen::Vector3d pose(t, 0, 0);  // the new report's dead reckoning, 1 m/s north
    const Eigen::Vector3d out =
        b.step(t, pose, k == 0 ? std::optional<Eigen::Vector3d>(pose + d) : std::nullopt);
    if (k == 0) {
      EXPECT_NEAR(out.x(), pose.x() + 10.0, 1e-12);
    } else if (k == 20) {
      EXPECT_NEAR(out.x(), pose.x() + 5.0, 1e-9);
    } else if (k >= 40) {
      EXPECT_NEAR(out.x(), pose.x(), 1e-9);
    }
    if (k > 0) {
      const double extra = (out.x() - prev.x()) / dt - 1.0;
      max_rate = std::max(max_rate, std::abs(extra));
      if (k == 1 || k == 40) {
        EXPECT_LT(std::abs(extra), 0.5) << k;  // 0.37: near zero at the ends
      }
    }
    prev = out;
  }
  EXPECT_NEAR(max_rate, 1.5 * 10.0 / 2.0, 0.05);
  EXPECT_EQ(b.last_offset_n(), Eigen::Vector3d::Zero());
}

TEST(ReportBlendTest, ReportDuringABlendStartsFromWhereItIs) {
  ReportBlend b(2.0);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  b.step(0.0, zero, Eigen::Vector3d(4, 0, 0));                  // blend of 4 m starts
  const Eigen::Vector3d mid = b.step(1.0, zero, std::nullopt);  // half way: 2 m
  EXPECT_NEAR(mid.x(), 2.0, 1e-12);
  // A newer report at 1 s whose dead reckoning is 1 m south of the old one's: the pose stays
  // where the blend was (continuous) and now blends 3 m in.
  const Eigen::Vector3d next(-1, 0, 0);
  EXPECT_NEAR(b.step(1.0, next, zero).x(), 2.0, 1e-12);
  EXPECT_NEAR(b.step(3.0, next, std::nullopt).x(), -1.0, 1e-12);
}

TEST(ReportBlendTest, HeadingDifferenceIsWrapped) {
  ReportBlend b(1.0);
  const double pi = std::numbers::pi;
  // New heading 0.1 rad, old 2 pi - 0.1 (the same as -0.1): the offset is -0.2 rad, not 2 pi.
  const Eigen::Vector3d out =
      b.step(0.0, Eigen::Vector3d(0, 0, 0.1), Eigen::Vector3d(0, 0, 2 * pi - 0.1));
  EXPECT_NEAR(out.z(), -0.1, 1e-12);
}

TEST(ReportBlendTest, BadBlendTimeIsRefused) {
  for (const double t : {-1.0, std::nan(""), HUGE_VAL}) {
    try {
      ReportBlend b(t);
      ADD_FAILURE() << "accepted " << t;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("blend_s"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace alongside::control
