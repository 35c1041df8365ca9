// Table-driven angle wrapping and unwrapping (coordination.md sec. 10).
#include "common/model/angles.h"

#include <gtest/gtest.h>

#include <numbers>
#include <vector>

namespace alongside::model {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct WrapCase {
  double in_deg, out_deg;
};

TEST(WrapToPiTest, Table) {
  const std::vector<WrapCase> cases = {{0, 0},      {179, 179}, {180, -180}, {-180, -180},
                                       {181, -179}, {359, -1},  {361, 1},    {-359, 1},
                                       {720, 0},    {-721, -1}, {540, -180}, {90, 90}};
  for (const auto& c : cases) {
    EXPECT_NEAR(wrap_to_pi(c.in_deg * kDeg), c.out_deg * kDeg, 1e-12) << "in " << c.in_deg;
  }
}

struct UnwrapCase {
  std::vector<double> in_deg, out_deg;
};

TEST(AngleUnwrapperTest, Table) {
  const std::vector<UnwrapCase> cases = {
      {{359, 1}, {359, 361}},                     // ang1=359 ang2=1 # diff=2
      {{1, 359}, {1, -1}},                        // the other way
      {{350, 10, 30, 50}, {350, 370, 390, 410}},  // steady turn through north
      {{10, 350, 330}, {10, -10, -30}},
      {{-179, 179}, {-179, -181}},
      {{0, 90, 180, 270, 360, 450}, {0, 90, 180, 270, 360, 450}},  // 90 deg steps
  };
  for (const auto& c : cases) {
    AngleUnwrapper u;
    for (size_t i = 0; i < c.in_deg.size(); ++i) {
      EXPECT_NEAR(u.unwrap(c.in_deg[i] * kDeg), c.out_deg[i] * kDeg, 1e-12)
          << "sample " << i << " of case starting " << c.in_deg[0];
    }
  }
}

}  // namespace
}  // namespace alongside::model
