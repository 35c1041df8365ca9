// common/record/foxglove.h: compass heading -> ENU yaw, n/a handling, the scene entities.

#include "common/record/foxglove.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace alongside::record {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Foxglove, CompassHeadingToEnuYaw) {
  // (heading rad clockwise from north, ENU yaw rad counter-clockwise from east)
  const std::vector<std::pair<double, double>> table = {
      {0.0, kPi / 2},      // north -> +y
      {kPi / 2, 0.0},      // east -> +x
      {kPi, -kPi / 2},     // south -> -y
      {3 * kPi / 2, kPi},  // west -> -x (wrapped to +pi, never -pi)
      {-kPi / 2, kPi},     // west again
      {kPi / 4, kPi / 4},  // north-east
      {2 * kPi + 0.1, kPi / 2 - 0.1},
  };
  for (const auto& [heading, yaw] : table) {
    EXPECT_NEAR(enu_yaw_rad(heading), yaw, 1e-12) << "heading " << heading;
    EXPECT_GT(enu_yaw_rad(heading), -kPi);
    EXPECT_LE(enu_yaw_rad(heading), kPi);
  }
}

TEST(Foxglove, LocationFixAndNotAvailable) {
  const auto fix = location_fix(63.45, 10.38, -1'500'000'000, "leader");
  ASSERT_TRUE(fix);
  EXPECT_EQ(fix->latitude(), 63.45);
  EXPECT_EQ(fix->longitude(), 10.38);
  EXPECT_EQ(fix->frame_id(), "leader");
  EXPECT_EQ(fix->timestamp().seconds(), -2);  // floor: -1.5 s = -2 s + 0.5e9 ns
  EXPECT_EQ(fix->timestamp().nanos(), 500'000'000);
  EXPECT_EQ(fix->position_covariance_type(), foxglove::LocationFix::UNKNOWN);
  const auto t = location_fix(-90.0, 180.0, 1'765'000'000'123'456'789, "x");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->timestamp().seconds(), 1'765'000'000);
  EXPECT_EQ(t->timestamp().nanos(), 123'456'789);
  EXPECT_FALSE(location_fix(91.0, 10.0, 0, "x"));   // AIS latitude n/a
  EXPECT_FALSE(location_fix(63.0, 181.0, 0, "x"));  // AIS longitude n/a
  EXPECT_FALSE(location_fix(std::nan(""), 10.0, 0, "x"));
  EXPECT_FALSE(location_fix(63.0, std::numeric_limits<double>::infinity(), 0, "x"));
}

TEST(Foxglove, SceneEntityPerShipInEnu) {
  ScenePose north;  // heading north, antenna 60 m from the bow of an 80 m hull, on the centre
  north.mmsi = 257'000'001;
  north.name = "LEADER";
  north.north_m = 100.0;
  north.east_m = -50.0;
  north.heading_rad = 0.0;
  north.length_m = 80.0;
  north.beam_m = 18.0;
  north.to_bow_m = 60.0;
  north.to_port_m = 9.0;
  north.source_time_ns = 3'000'000'007;
  north.role = SceneRole::kLeader;
  ScenePose east = north;  // same hull heading east, antenna 5 m to port of the centre
  east.mmsi = 257'000'002;
  east.name.clear();
  east.heading_rad = kPi / 2;
  east.to_port_m = 4.0;
  east.role = SceneRole::kVessel;

  const foxglove::SceneUpdate u = scene_update({north, east});
  ASSERT_EQ(u.entities_size(), 2);
  const foxglove::SceneEntity& a = u.entities(0);
  EXPECT_EQ(a.id(), "ship/257000001");
  EXPECT_EQ(a.frame_id(), "fleet_enu");
  EXPECT_EQ(a.timestamp().seconds(), 3);
  EXPECT_EQ(a.timestamp().nanos(), 7);
  ASSERT_EQ(a.cubes_size(), 1);
  ASSERT_EQ(a.arrows_size(), 1);
  ASSERT_EQ(a.texts_size(), 1);
  EXPECT_EQ(a.texts(0).text(), "LEADER (257000001)");
  // Hull centre 20 m ahead of the antenna: north -> +y in ENU.
  EXPECT_NEAR(a.cubes(0).pose().position().x(), -50.0, 1e-9);
  EXPECT_NEAR(a.cubes(0).pose().position().y(), 120.0, 1e-9);
  EXPECT_EQ(a.cubes(0).size().x(), 80.0);
  EXPECT_EQ(a.cubes(0).size().y(), 18.0);
  // Yaw pi/2 about +z.
  EXPECT_NEAR(a.cubes(0).pose().orientation().z(), std::sin(kPi / 4), 1e-12);
  EXPECT_NEAR(a.cubes(0).pose().orientation().w(), std::cos(kPi / 4), 1e-12);
  EXPECT_NEAR(a.arrows(0).pose().orientation().z(), std::sin(kPi / 4), 1e-12);
  EXPECT_NEAR(a.arrows(0).pose().position().x(), -50.0, 1e-9);  // arrow from the antenna
  EXPECT_NEAR(a.arrows(0).pose().position().y(), 100.0, 1e-9);

  const foxglove::SceneEntity& b = u.entities(1);
  // Heading east: 20 m ahead -> +x; centre 5 m to starboard (south) -> -y.
  EXPECT_NEAR(b.cubes(0).pose().position().x(), -30.0, 1e-9);
  EXPECT_NEAR(b.cubes(0).pose().position().y(), 95.0, 1e-9);
  EXPECT_NEAR(b.cubes(0).pose().orientation().z(), 0.0, 1e-12);  // yaw 0
  EXPECT_NEAR(b.cubes(0).pose().orientation().w(), 1.0, 1e-12);
  EXPECT_EQ(b.texts(0).text(), "257000002");
  bool has_role = false;
  for (const auto& kv : b.metadata()) has_role |= kv.key() == "role" && kv.value() == "vessel";
  EXPECT_TRUE(has_role);
  // Colours differ by role.
  EXPECT_NE(a.cubes(0).color().b(), b.cubes(0).color().b());
}

TEST(Foxglove, NotAvailableDimensionsAndHeading) {
  ScenePose p;
  p.mmsi = 1;
  p.north_m = 10.0;
  p.east_m = 20.0;
  p.heading_rad = std::nan("");
  p.length_m = 0.0;  // AIS n/a
  p.beam_m = std::nan("");
  p.to_bow_m = 0.0;
  p.to_port_m = 0.0;
  p.role = SceneRole::kTraffic;
  const foxglove::SceneUpdate u = scene_update({p});
  ASSERT_EQ(u.entities_size(), 1);
  const foxglove::SceneEntity& e = u.entities(0);
  EXPECT_EQ(e.cubes(0).size().x(), kDefaultLengthM);
  EXPECT_EQ(e.cubes(0).size().y(), kDefaultBeamM);
  // Antenna offsets n/a: the antenna is the hull centre.
  EXPECT_EQ(e.cubes(0).pose().position().x(), 20.0);
  EXPECT_EQ(e.cubes(0).pose().position().y(), 10.0);
  EXPECT_EQ(e.arrows_size(), 0);  // no heading, no arrow
  EXPECT_NE(e.texts(0).text().find("heading n/a"), std::string::npos);
  // Every number finite.
  EXPECT_TRUE(std::isfinite(e.cubes(0).pose().orientation().w()));
  // Antenna offsets beyond the hull are treated as n/a too.
  p.length_m = 30.0;
  p.beam_m = 8.0;
  p.to_bow_m = 300.0;
  p.to_port_m = 50.0;
  p.heading_rad = 0.0;
  const foxglove::SceneEntity f = scene_update({p}).entities(0);
  EXPECT_EQ(f.cubes(0).pose().position().x(), 20.0);
  EXPECT_EQ(f.cubes(0).pose().position().y(), 10.0);
  EXPECT_TRUE(scene_update({}).entities().empty());
}

}  // namespace
}  // namespace alongside::record
