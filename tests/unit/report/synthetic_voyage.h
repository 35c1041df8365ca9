#pragma once
// A synthetic voyage with known figures for the report tests (every expected value is derived
// in the comments). Status, command and report every 0.5 s; t0 = the fleet epoch kEpochNs.
//
// Run 1: vessel kVessel, follower 1, leader kLeader, statuses k = 0..99 at t = 0.5 k s.
//   k  0..9   along 2.0, across 1.0, heading 0.1 rad       |e| > band (0.5 m)
//   k 10..49  along 0.25, across -0.125, heading -0.02      inside (|e| = 0.2795 m)
//   k 50..69  broken_away, along 0, across 3.0             operator BREAK_AWAY
//   k 70..79  along 1.0                                     APPROACH after the break-away
//   k 80..99  along 0.125                                   inside
//   Setpoints: SET_STATION at 20.25 s applied at k = 41 (counter 0 -> 1, error inside: the
//   empty approach leaves one alongside phase); APPROACH at 22.25 s never applied (note);
//   BREAK_AWAY at 24.75 s applied at k = 50 (2); APPROACH at 34.75 s applied at k = 70 (3).
//   Modes: k 0,1 WAITING; 2..59 COORDINATING; 60..63 PREDICTING; 64,65 SAFE; 66,67 REENTERING;
//   68..99 COORDINATING.
//   Saturation: k 0..4 saturated_y, saturation_fraction 0.4.
//   Counters: commands_deadline_missed 1 from k = 5; reports_deadline_missed 1 from k = 61,
//   2 from k = 62.
//   Commands at every status time except k = 30: X = 100, Y = -50 for k < 10, else X = 10,
//   Y = 5; N = 2; valid 1.5 s.
// Run 2: the same follower restarted (sequence from 1): statuses k = 0..9 at t = 60 + 0.5 k,
//   along 0.1 (inside, but 5 s < the 10 s hold: never settled).
// Leader reports: seq s = 1..100 at t = 0.5 (s - 1) + 0.25 s, log time + 20 ms; seq 21..23 and
//   61..68 missing; seq 10 received twice. Positions on a line north from the fleet origin.
// Traffic 257000099: 3 reports. Own-ship states of kVessel: 5, on a line east.

#include <cstdint>

#include "common/ais/messages.h"
#include "common/record/voyage.h"

namespace alongside::report::test {

inline constexpr std::int64_t kEpochNs = 1'700'000'000'000'000'000;
inline constexpr std::int64_t kStepNs = 500'000'000;
inline constexpr std::uint32_t kLeader = 257'000'001;
inline constexpr std::uint32_t kVessel = 257'000'002;
inline constexpr std::uint32_t kTraffic = 257'000'099;

inline std::int64_t at_ns(double t_s) {
  return kEpochNs + static_cast<std::int64_t>(t_s * 1e9 + (t_s >= 0 ? 0.5 : -0.5));
}

template <typename T>
record::Stamped<T> stamped(std::int64_t source_ns, const T& sample, std::int64_t latency_ns = 0) {
  return {source_ns + latency_ns, source_ns, sample};
}

inline ais::CoordinationStatus status(std::uint64_t seq, std::int64_t t_ns) {
  ais::CoordinationStatus s;
  s.vessel_mmsi = kVessel;
  s.follower_id = 1;
  s.leader_mmsi = kLeader;
  s.sequence_number = seq;
  s.source_time_ns = t_ns;
  s.scheme = ais::Scheme::kObserverController;
  s.feedback = ais::Feedback::kOutput;
  s.mode = ais::CoordinationMode::kCoordinating;
  return s;
}

inline ais::PositionReport report(std::uint32_t mmsi, std::uint64_t seq, std::int64_t t_ns,
                                  double lat_deg, double lon_deg) {
  ais::PositionReport r;
  r.mmsi = mmsi;
  r.sequence_number = seq;
  r.source_time_ns = t_ns;
  r.latitude_deg = lat_deg;
  r.longitude_deg = lon_deg;
  return r;
}

inline record::Voyage synthetic_voyage() {
  using M = ais::CoordinationMode;
  record::Voyage v;
  v.fleet = {{"epoch_unix_ns", std::to_string(kEpochNs)},
             {"origin_lat_deg", "63.45"},
             {"origin_lon_deg", "10.38"},
             {"time_scale", "10"}};
  for (int k = 0; k < 100; ++k) {
    const std::int64_t t = kEpochNs + k * kStepNs;
    ais::CoordinationStatus s = status(static_cast<std::uint64_t>(k) + 1, t);
    if (k < 10) {
      s.along_error_m = 2.0, s.across_error_m = 1.0, s.heading_error_rad = 0.1;
    } else if (k < 50) {
      s.along_error_m = 0.25, s.across_error_m = -0.125, s.heading_error_rad = -0.02;
    } else if (k < 70) {
      s.along_error_m = 0.0, s.across_error_m = 3.0, s.broken_away = true;
    } else if (k < 80) {
      s.along_error_m = 1.0;
    } else {
      s.along_error_m = 0.125;
    }
    s.mode = k < 2    ? M::kWaiting
             : k < 60 ? M::kCoordinating
             : k < 64 ? M::kPredicting
             : k < 66 ? M::kSafe
             : k < 68 ? M::kReentering
                      : M::kCoordinating;
    if (k < 5) {
      s.saturated_y = true;
      s.saturation_fraction = 0.4;
    }
    s.commands_deadline_missed = k >= 5 ? 1 : 0;
    s.reports_deadline_missed = k >= 62 ? 2 : k >= 61 ? 1 : 0;
    s.setpoints_applied = k >= 70 ? 3 : k >= 50 ? 2 : k >= 41 ? 1 : 0;
    v.coordination_statuses.push_back(stamped(t, s, 1'000'000));

    if (k != 30) {
      ais::ThrustCommand c;
      c.vessel_mmsi = kVessel;
      c.follower_id = 1;
      c.sequence_number = static_cast<std::uint64_t>(k) + 1;
      c.source_time_ns = t;
      c.valid_for_ns = 1'500'000'000;
      c.force_x_n = k < 10 ? 100.0 : 10.0;
      c.force_y_n = k < 10 ? -50.0 : 5.0;
      c.moment_z_nm = 2.0;
      v.thrust_commands.push_back(stamped(t, c, 1'000'000));
    }
  }
  for (int k = 0; k < 10; ++k) {
    const std::int64_t t = kEpochNs + 120 * kStepNs + k * kStepNs;
    ais::CoordinationStatus s = status(static_cast<std::uint64_t>(k) + 1, t);
    s.along_error_m = 0.1;
    v.coordination_statuses.push_back(stamped(t, s));
  }
  const auto setpoint = [&](std::uint64_t seq, double t_s, ais::StationAction a) {
    ais::StationSetpoint sp;
    sp.vessel_mmsi = kVessel;
    sp.leader_mmsi = kLeader;
    sp.sequence_number = seq;
    sp.source_time_ns = at_ns(t_s);
    sp.distance_m = 1.0;
    sp.action = a;
    v.station_setpoints.push_back(stamped(sp.source_time_ns, sp));
  };
  setpoint(1, 20.25, ais::StationAction::kSetStation);
  setpoint(2, 22.25, ais::StationAction::kApproach);
  setpoint(3, 24.75, ais::StationAction::kBreakAway);
  setpoint(4, 34.75, ais::StationAction::kApproach);

  for (std::uint64_t seq = 1; seq <= 100; ++seq) {
    if ((seq >= 21 && seq <= 23) || (seq >= 61 && seq <= 68)) continue;
    const std::int64_t t = kEpochNs + static_cast<std::int64_t>(seq - 1) * kStepNs + kStepNs / 2;
    const ais::PositionReport r =
        report(kLeader, seq, t, 63.45 + 1e-5 * static_cast<double>(seq - 1), 10.38);
    v.position_reports.push_back(stamped(t, r, 20'000'000));
    if (seq == 10) v.position_reports.push_back(stamped(t, r, 30'000'000));
  }
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    const std::int64_t t = kEpochNs + static_cast<std::int64_t>(seq) * 1'000'000'000;
    v.position_reports.push_back(stamped(t, report(kTraffic, seq, t, 63.46, 10.40)));
  }
  for (int k = 0; k < 5; ++k) {
    ais::OwnShipState o;
    o.position = report(kVessel, static_cast<std::uint64_t>(k) + 1, kEpochNs + k * kStepNs, 63.45,
                        10.38 + 1e-5 * k);
    v.own_ship_states.push_back(stamped(o.position.source_time_ns, o));
  }
  v.notes = {"file /tmp/x.mcap: torn tail at offset 1234: Chunk of 500 bytes, file ends at 1500"};
  return v;
}

}  // namespace alongside::report::test
