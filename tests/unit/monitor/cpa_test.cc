// cpa: CPA / TCPA on known geometry (head-on, crossing, overtaking, parallel, diverging, no
// relative motion), the danger rule, and the prefiltered pair search against the brute force.
#include "services/monitor/cpa.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace alongside::monitor {
namespace {

using V = Eigen::Vector2d;

TEST(ClosestPointOfApproach, HeadOn) {
  // a at the origin northbound at 1 m/s, b 100 m north southbound at 1 m/s: they meet at 50 s.
  const Cpa c = closest_point_of_approach(V(0, 0), V(1, 0), V(100, 0), V(-1, 0));
  EXPECT_NEAR(c.cpa_m, 0.0, 1e-12);
  EXPECT_NEAR(c.tcpa_s, 50.0, 1e-12);
  // 10 m to the east of a's track: pass 10 m apart, port to port, at the same time.
  const Cpa off = closest_point_of_approach(V(0, 0), V(1, 0), V(100, 10), V(-1, 0));
  EXPECT_NEAR(off.cpa_m, 10.0, 1e-12);
  EXPECT_NEAR(off.tcpa_s, 50.0, 1e-12);
  EXPECT_TRUE(is_dangerous(off, 10.5, 60.0));
  EXPECT_FALSE(is_dangerous(off, 10.0, 60.0));  // strictly under the minimum
  EXPECT_FALSE(is_dangerous(off, 10.5, 49.0));  // too far ahead
}

TEST(ClosestPointOfApproach, Crossing) {
  // a northbound from the origin, b eastbound from 50 m north, 50 m west: both reach
  // [50, 0] at 50 s.
  const Cpa c = closest_point_of_approach(V(0, 0), V(1, 0), V(50, -50), V(0, 1));
  EXPECT_NEAR(c.cpa_m, 0.0, 1e-9);
  EXPECT_NEAR(c.tcpa_s, 50.0, 1e-9);
  // b 10 s late: at a's 50 s b is 10 m short; the CPA is 10 / sqrt(2) at 55 s.
  const Cpa late = closest_point_of_approach(V(0, 0), V(1, 0), V(50, -60), V(0, 1));
  EXPECT_NEAR(late.cpa_m, 10.0 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(late.tcpa_s, 55.0, 1e-9);
}

TEST(ClosestPointOfApproach, ParallelAndOvertaking) {
  // Same course, same speed, 5 m apart: never closer, never farther.
  const Cpa same = closest_point_of_approach(V(0, 0), V(3, 1), V(3, 4), V(3, 1));
  EXPECT_NEAR(same.cpa_m, 5.0, 1e-12);
  EXPECT_EQ(same.tcpa_s, 0.0);
  // b 100 m astern, 5 m to the east, 1 m/s faster: abeam in 100 s at 5 m.
  const Cpa overtaking = closest_point_of_approach(V(0, 0), V(1, 0), V(-100, 5), V(2, 0));
  EXPECT_NEAR(overtaking.cpa_m, 5.0, 1e-12);
  EXPECT_NEAR(overtaking.tcpa_s, 100.0, 1e-12);
  // Symmetric in a and b.
  const Cpa swapped = closest_point_of_approach(V(-100, 5), V(2, 0), V(0, 0), V(1, 0));
  EXPECT_NEAR(swapped.cpa_m, overtaking.cpa_m, 1e-12);
  EXPECT_NEAR(swapped.tcpa_s, overtaking.tcpa_s, 1e-12);
}

TEST(ClosestPointOfApproach, DivergingIsPastItsCpa) {
  // 10 m apart on one line, moving apart at 2 m/s: the CPA was 5 s ago, so no danger even
  // though they are close now.
  const Cpa c = closest_point_of_approach(V(0, 0), V(-1, 0), V(10, 0), V(1, 0));
  EXPECT_NEAR(c.tcpa_s, -5.0, 1e-12);
  EXPECT_NEAR(c.cpa_m, 0.0, 1e-12);
  EXPECT_FALSE(is_dangerous(c, 20.0, 60.0));
}

TEST(ClosestPointOfApproach, NoRelativeMotion) {
  // Both still, 3 m apart: the distance is the CPA, now.
  const Cpa still = closest_point_of_approach(V(1, 1), V(0, 0), V(4, 5), V(0, 0));
  EXPECT_NEAR(still.cpa_m, 5.0, 1e-12);
  EXPECT_EQ(still.tcpa_s, 0.0);
  EXPECT_TRUE(is_dangerous(still, 6.0, 60.0));
  // Relative speed under 1 mm/s counts as none (no huge TCPA from noise).
  const Cpa creeping = closest_point_of_approach(V(0, 0), V(0, 0), V(100, 0), V(-5e-4, 0));
  EXPECT_EQ(creeping.tcpa_s, 0.0);
  EXPECT_NEAR(creeping.cpa_m, 100.0, 1e-12);
}

std::vector<CpaTrack> random_fleet(std::size_t n, double box_m, double max_speed_mps,
                                   unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-box_m / 2, box_m / 2);
  std::uniform_real_distribution<double> speed(0.0, max_speed_mps);
  std::uniform_real_distribution<double> course(0.0, 2 * 3.141592653589793);
  std::vector<CpaTrack> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = i % 7 == 0 ? 0.0 : speed(rng), c = course(rng);
    out.push_back({static_cast<std::uint32_t>(300'000'000 + i), V(pos(rng), pos(rng)),
                   V(s * std::cos(c), s * std::sin(c))});
  }
  return out;
}

TEST(DangerousPairs, FindsWhatTheBruteForceFindsWithFarFewerTests) {
  const CpaSearch search{50.0, 60.0, std::nullopt};
  for (const unsigned seed : {1U, 2U, 3U}) {
    const std::vector<CpaTrack> fleet = random_fleet(600, 5000.0, 6.0, seed);
    CpaSearchStats stats;
    const auto fast = dangerous_pairs(fleet, search, &stats);
    const auto brute = dangerous_pairs_brute_force(fleet, search);
    ASSERT_FALSE(brute.empty()) << "seed " << seed << ": the test needs some dangerous pairs";
    EXPECT_EQ(fast, brute) << "seed " << seed;
    EXPECT_EQ(stats.tracks, 600U);
    EXPECT_LT(stats.pair_tests, 600U * 599U / 2U / 5U) << "seed " << seed;  // the prefilter works
    // Closest first, each pair once with the smaller MMSI first.
    for (std::size_t i = 0; i < fast.size(); ++i) {
      EXPECT_LT(fast[i].mmsi_a, fast[i].mmsi_b);
      if (i > 0) {
        EXPECT_LE(fast[i - 1].cpa.cpa_m, fast[i].cpa.cpa_m);
      }
      EXPECT_TRUE(is_dangerous(fast[i].cpa, search.cpa_min_m, search.tcpa_max_s));
    }
  }
}

TEST(DangerousPairs, ClustersOutliersAndFastTracks) {
  // A tight cluster, a far outlier (a huge bounding box) and a very fast track crossing it.
  std::vector<CpaTrack> fleet = random_fleet(200, 300.0, 1.0, 7);
  fleet.push_back({400'000'001, V(2e6, -3e6), V(0, 0)});
  fleet.push_back({400'000'002, V(2e6, -3e6 + 10), V(0, 0)});  // close to the outlier
  fleet.push_back({400'000'003, V(-3000, 0), V(60, 0)});       // reaches the cluster in 50 s
  const CpaSearch search{20.0, 60.0, std::nullopt};
  const auto fast = dangerous_pairs(fleet, search);
  EXPECT_EQ(fast, dangerous_pairs_brute_force(fleet, search));
  bool outliers = false, fast_one = false;
  for (const CpaPair& p : fast) {
    outliers = outliers || (p.mmsi_a == 400'000'001 && p.mmsi_b == 400'000'002);
    fast_one = fast_one || p.mmsi_b == 400'000'003;
  }
  EXPECT_TRUE(outliers);
  EXPECT_TRUE(fast_one);
}

TEST(DangerousPairs, SkipsTheExcludedPairAndBadTracks) {
  std::vector<CpaTrack> fleet = {{257'000'001, V(0, 0), V(0, 0)},
                                 {257'000'002, V(0, 1), V(0, 0)},
                                 {257'000'003, V(0, 2), V(0, 0)}};
  CpaSearch search{5.0, 60.0, std::pair<std::uint32_t, std::uint32_t>{257'000'002, 257'000'001}};
  auto pairs = dangerous_pairs(fleet, search);
  ASSERT_EQ(pairs.size(), 2U);               // 1-3 and 2-3, not the excluded 1-2
  EXPECT_EQ(pairs[0].mmsi_a, 257'000'002U);  // 1 m: the closest first
  EXPECT_EQ(pairs[0].mmsi_b, 257'000'003U);
  EXPECT_NEAR(pairs[0].range_m, 1.0, 1e-12);
  EXPECT_EQ(pairs[1].mmsi_a, 257'000'001U);
  fleet[2].p_n_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(dangerous_pairs(fleet, search).empty());
  EXPECT_TRUE(dangerous_pairs({}, search).empty());
  EXPECT_TRUE(dangerous_pairs({fleet[0]}, search).empty());
}

}  // namespace
}  // namespace alongside::monitor
