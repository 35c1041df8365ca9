#pragma once
// Test samples for the monitor core: a config, valid reports / states / statuses / commands at
// given NED positions and scenario times (shared by the monitor unit tests).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "services/monitor/monitor_core.h"

namespace alongside::monitor::samples {

inline constexpr double kPi = std::numbers::pi;
inline constexpr std::uint32_t kLeader = 257'000'001;
inline constexpr std::uint32_t kVessel = 257'000'002;
inline constexpr std::int64_t kEpochNs = 1'700'000'000'000'000'000;
inline constexpr std::int64_t kSecondNs = 1'000'000'000;
inline constexpr ais::GeoPoint kOrigin{63.45, 10.38};

inline const ais::LocalNedFrame& frame() {
  static const ais::LocalNedFrame f(kOrigin);
  return f;
}

/// Scenario time t_s as Unix ns.
inline std::int64_t at(double t_s) { return kEpochNs + std::llround(t_s * 1e9); }

inline MonitorConfig config() {
  MonitorConfig c;
  c.leader_mmsi = kLeader;
  c.vessel_mmsi = kVessel;
  c.origin = kOrigin;
  c.reference = {1.0, -kPi / 2, 0.0};  // t5.1: 1 m to port
  c.epoch_unix_ns = kEpochNs;
  c.start_unix_ns = kEpochNs;
  c.steady_from_s = 0.0;
  c.stale_after_s = 1.0;
  c.period_s = 1.0;
  return c;
}

/// A valid report of `mmsi` at NED [n, e], heading psi (frame angles), source time t_s; the
/// course is the heading.
inline ais::PositionReport report(std::uint32_t mmsi, std::uint64_t seq, double t_s, double n,
                                  double e, double psi, double sog_mps = 0.0) {
  ais::PositionFix fix;
  fix.mmsi = mmsi;
  fix.sequence_number = seq;
  fix.source_time_ns = at(t_s);
  fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  fix.sog_mps = sog_mps;
  const ais::GeoPoint p = frame().to_geodetic_2d(Eigen::Vector2d(n, e));
  fix.position = p;
  fix.heading_rad = ais::wrap_rad_2pi(frame().heading_at(p, psi));
  fix.cog_rad = fix.heading_rad;
  const auto r = ais::encode(fix);
  EXPECT_TRUE(r.ok());
  return r.value();
}

inline ais::OwnShipState own(std::uint64_t seq, double t_s, double n, double e, double psi) {
  ais::OwnShipState s;
  s.position = report(kVessel, seq, t_s, n, e, psi);
  return s;
}

inline ais::CoordinationStatus status(std::uint32_t follower_id, std::uint64_t seq, double t_s) {
  ais::CoordinationStatus s;
  s.vessel_mmsi = kVessel;
  s.leader_mmsi = kLeader;
  s.follower_id = follower_id;
  s.sequence_number = seq;
  s.source_time_ns = at(t_s);
  s.mode = ais::CoordinationMode::kCoordinating;
  s.scheme = ais::Scheme::kObserverController;
  s.feedback = ais::Feedback::kState;
  s.reference_distance_m = 1.0;
  s.reference_bearing_rad = -kPi / 2;
  return s;
}

inline ais::ThrustCommand command(std::uint32_t follower_id, std::uint64_t seq, double t_s) {
  ais::ThrustCommand c;
  c.vessel_mmsi = kVessel;
  c.follower_id = follower_id;
  c.sequence_number = seq;
  c.source_time_ns = at(t_s);
  c.valid_for_ns = 30'000'000;
  c.force_y_n = 2.5;
  return c;
}

/// The alarm of kind k that is active now, or nullptr.
inline const Alarm* active_alarm(const Snapshot& s, AlarmKind k) {
  for (const Alarm& a : s.alarms) {
    if (a.kind == k && a.active) return &a;
  }
  return nullptr;
}
inline bool has_alarm(const Snapshot& s, AlarmKind k) { return active_alarm(s, k) != nullptr; }
inline std::size_t active_count(const Snapshot& s) {
  std::size_t n = 0;
  for (const Alarm& a : s.alarms) n += a.active ? 1 : 0;
  return n;
}
/// The listed alarm with this id, or nullptr.
inline const Alarm* listed(const Snapshot& s, const std::string& id) {
  for (const Alarm& a : s.alarms) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

inline const TopicStatus& topic(const Snapshot& s, Topic t) {
  return s.topics[static_cast<std::size_t>(t)];
}

}  // namespace alongside::monitor::samples
