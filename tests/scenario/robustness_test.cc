// Robustness of T5.1 (thesis Sec. 5.3, coordination.md sec. 9): each disturbance alone and all
// at once, the cases of sim::robustness_cases() (common/sim/studies.h, which alongside-sim
// --study robustness runs too). The scheme is only ultimately bounded under them; each case
// asserts a bound and reports the figures it reached.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "common/sim/studies.h"
#include "tests/scenario/scenario_fixture.h"

namespace alongside::sim {
namespace {

// The finding test below covers this case: it asserts the follower is pushed off station.
constexpr const char* kFindingCase = "all_saturated";

struct Bound {
  double max_position_error_m;  // the bound asserted on the steady window (150-300 s)
  double max_heading_error_rad;
};

// Bounds by case name; every case of robustness_cases() but kFindingCase must have one.
const std::map<std::string, Bound>& bounds() {
  static const std::map<std::string, Bound> kBounds = {
      {"ideal", {0.02, 0.01}},
      {"model_errors", {0.05, 0.05}},
      // The observer-controller has no integral action: the unmodelled drag of a 0.2-0.3 m/s
      // cross current on Cybership II (about 3 N in sway, mostly through D_N) is held by Kp
      // alone, 3 N / 50 N/m = 6 cm.
      {"current", {0.1, 0.05}},
      {"bias", {0.05, 0.05}},
      {"noise", {0.1, 0.1}},
      {"saturation", {0.05, 0.05}},
      // Fig. 5.8: everything but saturation ("the combined disturbance vector ... is larger
      // than the available control forces", Sec. 5.3.3).
      {"all", {0.15, 0.1}},
  };
  return kBounds;
}

StudyCase robustness_case(const std::string& name) {
  for (const StudyCase& c : robustness_cases()) {
    if (c.name == name) return c;
  }
  ADD_FAILURE() << "robustness_cases() has no case " << name;
  return {};
}

std::vector<StudyCase> bounded_cases() {
  std::vector<StudyCase> out;
  for (const StudyCase& c : robustness_cases()) {
    if (c.name != kFindingCase) out.push_back(c);
  }
  return out;
}

}  // namespace

// In the namespace of StudyCase, for gtest to find it.
void PrintTo(const StudyCase& c, std::ostream* os) { *os << c.name; }

namespace {

TEST(RobustnessCasesTest, EveryCaseHasABoundOrAFindingTest) {
  const std::vector<StudyCase> cases = robustness_cases();
  ASSERT_EQ(cases.size(), bounds().size() + 1);
  for (const StudyCase& c : cases) {
    EXPECT_TRUE(c.name == kFindingCase || bounds().count(c.name) == 1) << c.name;
  }
}

class RobustnessTest : public ::testing::TestWithParam<StudyCase> {};

TEST_P(RobustnessTest, T51StaysBounded) {
  const StudyCase& c = GetParam();
  const auto bound = bounds().find(c.name);
  ASSERT_NE(bound, bounds().end()) << "no bound for case " << c.name;
  // Bounded, not growing: the worst error of the last quarter of the run is no worse than
  // that of the third quarter (with a margin for noise).
  double third_quarter = 0.0, last_quarter = 0.0;
  RunOptions o;
  o.on_sample = [&](const Sample& x) {
    if (x.t_s >= 150.0 && x.t_s < 225.0)
      third_quarter = std::max(third_quarter, x.position_error_m);
    if (x.t_s >= 225.0) last_quarter = std::max(last_quarter, x.position_error_m);
  };
  const Summary s =
      testing::run_and_record(testing::builtin("t5.1", c.overrides), "t5.1+" + c.name, o);
  ASSERT_TRUE(s.finite);
  EXPECT_LT(s.max_position_error_m, bound->second.max_position_error_m);
  EXPECT_LT(s.max_heading_error_rad, bound->second.max_heading_error_rad);
  EXPECT_LE(last_quarter, 1.5 * third_quarter + 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Sec53, RobustnessTest, ::testing::ValuesIn(bounded_cases()),
                         [](const auto& p) { return p.param.name; });

TEST(RobustnessFindingTest, AllDisturbancesExceedCybershipIIThrustLimits) {
  // What the thesis says and does not plot (Sec. 5.3.3): the combined disturbance is larger
  // than the model ship's actuators. With the limits on, the follower saturates most of the
  // time and is pushed off station; the run stays finite.
  const StudyCase c = robustness_case(kFindingCase);
  const Summary s =
      testing::run_and_record(testing::builtin("t5.1", c.overrides), "t5.1+all+saturation");
  ASSERT_TRUE(s.finite);
  EXPECT_GT(s.saturated_fraction, 0.5);
  EXPECT_GT(s.max_position_error_m, 0.15);  // worse than any unsaturated case above
}

}  // namespace
}  // namespace alongside::sim
