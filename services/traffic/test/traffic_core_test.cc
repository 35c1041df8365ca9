// alongside::traffic::TrafficSim without DDS: tracks, identities and AIS fields.
#include "services/traffic/traffic_core.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>

#include "common/ais/position_fix.h"
#include "common/ais/validate.h"

namespace alongside::traffic {
namespace {

constexpr ais::GeoPoint kOrigin{63.45, 10.38};

TrafficOptions options(std::size_t n) {
  TrafficOptions o;
  o.vessels = n;
  o.seed = 11;
  o.area_m = 4000.0;
  o.centre_north_m = 1000.0;
  o.centre_east_m = -500.0;
  o.avoid_mmsi = {257'000'001, 257'000'002};
  return o;
}

TEST(TrafficSim, PickedSpreadsExactlyFloorNFractionOverTheIndices) {
  for (const double f : {0.0, 0.1, 0.3, 0.25, 1.0}) {
    for (const std::size_t n : {1U, 7U, 100U, 1000U}) {
      std::size_t count = 0;
      for (std::size_t i = 0; i < n; ++i) count += picked(i, f) ? 1 : 0;
      EXPECT_EQ(count, static_cast<std::size_t>(std::floor(static_cast<double>(n) * f)))
          << "f " << f << " n " << n;
    }
  }
}

TEST(TrafficSim, SameSeedSameTracksAndVesselIDoesNotDependOnN) {
  TrafficSim a(options(50)), b(options(50)), c(options(200));
  TrafficOptions other = options(50);
  other.seed = 12;
  TrafficSim d(other);
  bool differs = false;
  for (std::size_t i = 0; i < 50; ++i) {
    for (double t = 0.0; t <= 600.0; t += 7.0) {
      a.advance(i, t);
      b.advance(i, t);
      c.advance(i, t);
      d.advance(i, t);
    }
    EXPECT_EQ(a.kinematics(i).p_n_m, b.kinematics(i).p_n_m) << i;
    EXPECT_EQ(a.kinematics(i).p_n_m, c.kinematics(i).p_n_m) << i;
    EXPECT_EQ(a.identity(i).name, c.identity(i).name) << i;
    differs = differs || a.kinematics(i).p_n_m != d.kinematics(i).p_n_m;
  }
  EXPECT_TRUE(differs) << "another seed gave the same tracks";
}

// An hour at 1 Hz: every fix encodes and validates, every vessel stays in the box, vessels
// under way turn now and then, and the distance between two reports is speed x time.
TEST(TrafficSim, AnHourOfReportsIsValidInsideTheBoxAndTurns) {
  const TrafficOptions o = options(200);
  TrafficSim sim(o);
  const ais::LocalNedFrame frame(kOrigin);
  std::size_t turned = 0, under_way = 0;
  for (std::size_t i = 0; i < sim.size(); ++i) {
    const double course0 = sim.kinematics(i).course_rad;
    bool turned_i = false;
    Eigen::Vector2d prev = sim.kinematics(i).p_n_m;
    for (int k = 1; k <= 3600; ++k) {
      const double t_s = k;
      const ais::PositionFix fix =
          sim.position_fix(i, t_s, frame, k, 1'700'000'000'000'000'000 + k);
      const ais::Result<ais::PositionReport> report = ais::encode(fix);
      ASSERT_TRUE(report) << report.error().message();
      ASSERT_TRUE(ais::validate(report.value())) << i << " t " << t_s;
      const TrafficKinematics& kin = sim.kinematics(i);
      ASSERT_LE(std::abs(kin.p_n_m.x() - o.centre_north_m), 0.5 * o.area_m) << i;
      ASSERT_LE(std::abs(kin.p_n_m.y() - o.centre_east_m), 0.5 * o.area_m) << i;
      ASSERT_LE((kin.p_n_m - prev).norm(), kin.speed_mps * 1.0 + 1e-6) << i;
      prev = kin.p_n_m;
      // The position the report carries is the track's (to well under a metre).
      ASSERT_LT((frame.to_ned_2d(*fix.position) - kin.p_n_m).norm(), 1e-3);
      if (std::abs(std::remainder(kin.course_rad - course0, 2 * std::numbers::pi)) > 0.2) {
        turned_i = true;
      }
    }
    if (sim.kinematics(i).speed_mps > 0.0) {
      ++under_way;
      turned += turned_i ? 1 : 0;
    }
  }
  EXPECT_GT(under_way, 170U);
  EXPECT_EQ(turned, under_way) << "every vessel under way turns within an hour";
}

TEST(TrafficSim, IdentitiesAreValidAisAndNotAvailableAsConfigured) {
  TrafficSim sim(options(1000));
  std::set<std::uint32_t> mmsis;
  std::size_t na = 0, class_b = 0;
  const ais::LocalNedFrame frame(kOrigin);
  for (std::size_t i = 0; i < sim.size(); ++i) {
    const TrafficIdentity& id = sim.identity(i);
    mmsis.insert(id.mmsi);
    const ais::StaticVoyageData d = sim.static_voyage_data(i, 0, 1'700'000'000'000'000'000);
    ASSERT_TRUE(ais::validate(d)) << ais::validate(d).error().message();
    EXPECT_FALSE(d.name.empty());
    const ais::PositionFix fix = sim.position_fix(i, 1.0, frame, 0, 1'700'000'001'000'000'000);
    if (id.motion_not_available) {
      ++na;
      EXPECT_FALSE(fix.heading_rad || fix.sog_mps || fix.cog_rad) << i;
    } else {
      EXPECT_TRUE(fix.heading_rad && fix.sog_mps) << i;
    }
    if (id.ais_class == ais::AisClass::kB) {
      ++class_b;
      EXPECT_FALSE(fix.navigation_status || fix.rate_of_turn_radps) << i;
      EXPECT_EQ(d.imo, 0U);
    }
  }
  EXPECT_EQ(mmsis.size(), 1000U);
  EXPECT_EQ(*mmsis.begin(), 257'100'000U);
  EXPECT_EQ(na, 100U);
  EXPECT_EQ(class_b, 300U);
}

TEST(TrafficSim, BadOptionsThrowNamingTheField) {
  const auto message = [](TrafficOptions o) -> std::string {
    try {
      TrafficSim sim(o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  TrafficOptions o = options(10);
  o.vessels = 0;
  EXPECT_NE(message(o).find("vessels"), std::string::npos);
  o = options(10);
  o.first_mmsi = 256'999'995;
  EXPECT_NE(message(o).find("257000001"), std::string::npos);
  o = options(10);
  o.area_m = std::nan("");
  EXPECT_NE(message(o).find("area_m"), std::string::npos);
  o = options(10);
  o.not_available_fraction = -0.1;
  EXPECT_NE(message(o).find("not_available_fraction"), std::string::npos);
  o = options(10);
  o.first_mmsi = 999'999'995;
  EXPECT_NE(message(o).find("first_mmsi"), std::string::npos);
}

}  // namespace
}  // namespace alongside::traffic
