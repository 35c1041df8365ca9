// The manipulator case (Sec. 4.4.4, coordination.md sec. 7): scenario t4.4m.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/scenario/scenario_fixture.h"

namespace alongside::sim {
namespace {

using testing::builtin;
using testing::run_and_record;

TEST(ManipulatorScenarioTest, T44mConvergesUnder1cmAfter10s) {
  double worst_after_10 = 0.0;
  RunOptions o;
  o.on_sample = [&](const Sample& x) {
    if (x.t_s >= 10.0) worst_after_10 = std::max(worst_after_10, x.position_error_m);
  };
  const Summary s = run_and_record(builtin("t4.4m"), "t4.4m", o);
  ASSERT_TRUE(s.finite) << s.failure;
  EXPECT_EQ(s.scheme, "virtual_vehicle");
  EXPECT_LT(worst_after_10, 0.01);
  std::printf("[ figures  ] t4.4m: worst position error after 10 s %.4f m\n", worst_after_10);
}

TEST(ManipulatorScenarioTest, T44mWithTheThesisGainsRunsIntoTheSingularity) {
  // What the thesis's gains do in a shared base frame (see t4_4m.pbtxt): the run stops with a
  // clear reason instead of integrating through a singular Jacobian.
  const Summary s = run(
      builtin("t4.4m",
              {"coordination.gains.kp.diag=[700,700,700]",
               "coordination.gains.kd.diag=[450,450,450]", "coordination.gains.l1.diag=[1,1,1]",
               "coordination.gains.l2.diag=[1,1,1]", "coordination.gains.lambda.diag=[0.1,0.1,0.1]",
               "coordination.acceleration_feedforward=false"}));
  EXPECT_FALSE(s.finite);
  EXPECT_NE(s.failure.find("singular"), std::string::npos) << s.failure;
  EXPECT_GT(s.non_finite_time_s, 1.0);
}

TEST(ManipulatorScenarioTest, RatesAgreeWithin20Percent) {
  const Summary at200 = run(builtin("t4.4m"));
  const Summary at100 = run(builtin("t4.4m", {"control_rate_hz=100"}));
  ASSERT_TRUE(at200.finite && at100.finite);
  EXPECT_NEAR(at100.max_position_error_m, at200.max_position_error_m,
              0.2 * at200.max_position_error_m + 1e-4);
}

}  // namespace
}  // namespace alongside::sim
