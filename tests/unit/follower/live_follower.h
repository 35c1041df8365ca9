#pragma once
// A "live" follower for the re-run tests (issue 8): follower::Coordinator single-threaded in a
// closed loop (the scenario's Cybership II plant under its own commands, the t5.x leader's
// sine track reported at 10 Hz), every sample delivered with a seeded random latency and
// captured as a record::Voyage in arrival order (log time = arrival), with the commands and
// 5 Hz statuses it published.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/config/scenario_loader.h"
#include "common/model/plant.h"
#include "common/record/voyage.h"
#include "common/sim/scenario_setup.h"
#include "services/follower/coordinator.h"

namespace alongside::follower::live {

constexpr Identity kIds{257'000'001, 257'000'002};
constexpr std::uint32_t kOtherVesselMmsi = 257'000'009;
constexpr std::int64_t kEpochNs = 1'765'000'000'000'000'000;  // 2025-12-06, scenario t = 0
constexpr std::int64_t kReportPeriodNs = 100'000'000;         // the leader's 10 Hz
constexpr std::int64_t kMsNs = 1'000'000;

inline FollowerConfig base_config() {
  FollowerConfig c;
  c.setup = sim::setup_from_config(config::load_scenario("t5.1"));
  c.ids = kIds;
  c.follower_id = 4242;
  c.period_ns = std::llround(1e9 / c.setup.control_rate_hz);
  c.valid_for_ns = command_valid_for_ns(c.period_ns, 0.1, 1.0);
  c.origin = ais::GeoPoint{63.45, 10.38};
  return c;
}

/// The t5.x leader's track: N = U t, E = A sin(w t), heading along the tangent.
struct SineTrack {
  double u = 0.1, a = 1.0, w = 0.1;
  Eigen::Vector3d pose(double t) const {
    return {u * t, a * std::sin(w * t), std::atan2(a * w * std::cos(w * t), u)};
  }
  Eigen::Vector2d velocity(double t) const { return {u, a * w * std::cos(w * t)}; }
  double yaw_rate(double t) const {
    const double de = a * w * std::cos(w * t), dde = -a * w * w * std::sin(w * t);
    return u * dde / (u * u + de * de);
  }
};

/// A scheduled operator command: sent at at_s (arrives then).
struct ScheduledSetpoint {
  double at_s = 0.0;
  ais::StationSetpoint setpoint;
  /// Its source time this long before it arrives (a replayed recording: older than
  /// GateLimits::max_age_s is dropped as too old).
  double stamp_age_s = 0.0;
};

struct LiveOptions {
  double duration_s = 60.0;
  /// Leader reports with source time in [from, to) s are not delivered (a dead link).
  std::optional<std::pair<double, double>> drop_reports;
  std::vector<ScheduledSetpoint> setpoints;
  /// Follower instances, [start, stop) s each, follower_id 4242, 4243, ...; none: one from 0 to
  /// the end. Between instances no follower runs (the vessel gets no thrust) and what arrives
  /// is recorded only; an instance starting past kJoinLateAfterNs joins a running fleet and
  /// hears what arrives from the control period before its first step on (as the live one,
  /// whose readers come up just before it).
  std::vector<std::pair<double, double>> instances;
  /// The first instance's readers hand it what arrives in its first this-many seconds only at
  /// their end (a reader matched a little after its writer: the recorder logged the samples at
  /// their arrival, the follower got them later; Fast DDS under load).
  double first_samples_late_s = 0.0;
};

inline LiveOptions lasting(double duration_s) {
  LiveOptions o;
  o.duration_s = duration_s;
  return o;
}

/// What the live run did.
struct LiveRun {
  record::Voyage voyage;
  std::vector<ais::CoordinationMode> modes_entered;
  std::size_t commands = 0, setpoints_applied = 0, late_reports = 0;
  std::set<std::uint64_t> commanded;  ///< sequence numbers
};

/// One sample on its way to the follower.
struct InFlight {
  std::int64_t arrival_ns = 0;
  std::uint64_t order = 0;  ///< publication order (ties)
  enum Kind { kReport, kOwn, kSetpoint } kind = kReport;
  ais::PositionReport report;
  ais::OwnShipState own;
  ais::StationSetpoint setpoint;
};

inline ais::PositionReport leader_report(const ais::LocalNedFrame& frame, const SineTrack& track,
                                         std::uint64_t seq, std::int64_t t_ns) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  const Eigen::Vector3d x = track.pose(t);
  const Eigen::Vector2d v = track.velocity(t);
  ais::PositionFix fix;
  fix.mmsi = kIds.leader_mmsi;
  fix.sequence_number = seq;
  fix.source_time_ns = kEpochNs + t_ns;
  const ais::GeoPoint p = frame.to_geodetic_2d(x.head<2>());
  fix.position = p;
  fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(p, x.z()));
  fix.sog_mps = v.norm();
  fix.cog_rad = ais::wrap_rad_2pi(frame.heading_at(p, std::atan2(v.y(), v.x())));
  fix.rate_of_turn_radps = track.yaw_rate(t);
  const auto r = ais::encode(fix);
  EXPECT_TRUE(r.ok());
  return r.value();
}

inline ais::OwnShipState own_state(const ais::LocalNedFrame& frame, const model::VesselState& x,
                                   std::uint64_t seq, std::int64_t t_ns) {
  ais::OwnShipFix fix;
  fix.position.mmsi = kIds.vessel_mmsi;
  fix.position.sequence_number = seq;
  fix.position.source_time_ns = kEpochNs + t_ns;
  const ais::GeoPoint p = frame.to_geodetic_2d(x.eta_n.head<2>());
  fix.position.position = p;
  fix.position.heading_rad = ais::wrap_rad_2pi(frame.heading_at(p, x.eta_n.z()));
  fix.velocity_uv_b_mps = x.nu_b.head<2>();
  fix.yaw_rate_radps = x.nu_b.z();
  const auto r = ais::encode(fix);
  EXPECT_TRUE(r.ok());
  return r.value();
}

/// The live follower, single-threaded: before step k every sample that arrived by t_k is
/// handed to the Coordinator (as the DDS listeners would, with the arrival time as the
/// listener's now) and recorded with its arrival as log time; the command goes to the plant at
/// once; statuses at 5 Hz.
/// One step of a live instance: the command to the plant (none: no thrust), a status every 20
/// steps from its first (the live loop's 5 Hz at 100 Hz).
inline void step_once(Coordinator& coord, std::int64_t k, std::int64_t now, std::int64_t first_step,
                      std::uint64_t& status_seq, Eigen::Vector3d& tau, LiveRun& run) {
  const StepOutput out = coord.step(k, now, LinkEvents{});
  EXPECT_FALSE(out.failure) << out.failure->detail;
  for (const SetpointOutcome& s : out.setpoints) run.setpoints_applied += s.outcome.applied;
  if (out.mode_change) run.modes_entered.push_back(out.mode_change->to);
  if (out.command) {
    ++run.commands;
    run.commanded.insert(out.command->sequence_number);
    run.voyage.thrust_commands.push_back({now, out.command->source_time_ns, *out.command});
    tau = Eigen::Vector3d(out.command->force_x_n, out.command->force_y_n, out.command->moment_z_nm);
  } else {
    tau.setZero();
  }
  if ((k - first_step) % 20 == 0) {
    StatusInput in = coord.status_input();
    in.sequence_number = status_seq++;
    in.source_time_ns = now;
    run.voyage.coordination_statuses.push_back({now, now, make_status(in)});
  }
}

inline LiveRun run_live(const FollowerConfig& config, const LiveOptions& opt) {
  LiveRun run;
  const ais::LocalNedFrame frame(config.origin);
  std::optional<Coordinator> coord;
  const std::int64_t period = config.period_ns;
  std::vector<InFlight> held_late;  // LiveOptions::first_samples_late_s
  std::vector<std::pair<std::int64_t, std::int64_t>> instances;  // [first, end) steps
  for (const auto& [from_s, to_s] : opt.instances) {
    instances.emplace_back(std::llround(from_s * 1e9) / period, std::llround(to_s * 1e9) / period);
  }
  if (instances.empty()) instances.emplace_back(0, std::numeric_limits<std::int64_t>::max());
  std::size_t instance = 0;
  std::int64_t first_step = 0;
  const model::VesselModel plant(config.setup.follower_params);
  model::VesselState x = config.setup.follower_initial;
  const SineTrack track;
  std::mt19937_64 rng(8);
  std::uniform_int_distribution<std::int64_t> report_latency(0, 15 * kMsNs),
      own_latency(0, 8 * kMsNs);
  std::vector<InFlight> flight;
  std::uint64_t order = 0, report_seq = 0, own_seq = 0, status_seq = 0;
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();
  const auto publish_report = [&](std::int64_t t_ns) {
    const double t = static_cast<double>(t_ns) * 1e-9;
    const ais::PositionReport rep = leader_report(frame, track, report_seq++, t_ns);
    if (opt.drop_reports && t >= opt.drop_reports->first && t < opt.drop_reports->second) return;
    InFlight f;
    f.arrival_ns = kEpochNs + t_ns + report_latency(rng);
    f.order = order++;
    f.kind = InFlight::kReport;
    f.report = rep;
    flight.push_back(f);
  };
  const auto publish_own = [&](std::int64_t t_ns) {
    InFlight f;
    f.arrival_ns = kEpochNs + t_ns + own_latency(rng);
    f.order = order++;
    f.kind = InFlight::kOwn;
    f.own = own_state(frame, x, own_seq++, t_ns);
    flight.push_back(f);
  };
  for (const ScheduledSetpoint& s : opt.setpoints) {
    InFlight f;
    f.arrival_ns = kEpochNs + std::llround(s.at_s * 1e9);
    f.order = order++;
    f.kind = InFlight::kSetpoint;
    f.setpoint = s.setpoint;
    f.setpoint.source_time_ns = f.arrival_ns - std::llround(s.stamp_age_s * 1e9);
    flight.push_back(f);
  }
  publish_report(0);
  publish_own(0);
  const auto k_end = static_cast<std::int64_t>(std::llround(opt.duration_s * 1e9)) / period;
  const int sub =
      static_cast<int>(std::lround(config.setup.plant_rate_hz / config.setup.control_rate_hz));
  for (std::int64_t k = 0; k <= k_end; ++k) {
    const std::int64_t t_ns = k * period;
    const std::int64_t now = kEpochNs + t_ns;
    if (coord && instance < instances.size() && k >= instances[instance].second) {
      coord.reset();
      ++instance;
    }
    if (!coord && instance < instances.size() && k >= instances[instance].first) {
      FollowerConfig c = config;
      c.follower_id = config.follower_id + static_cast<std::uint32_t>(instance);
      coord.emplace(c, frame);
      if (t_ns > kJoinLateAfterNs) coord->join_running_fleet();
      first_step = k;
      status_seq = 0;
    }
    // Deliver what arrived, in arrival order (to the follower if one runs and its readers were
    // up: from the control period before its first step).
    std::stable_sort(flight.begin(), flight.end(), [](const InFlight& a, const InFlight& b) {
      return a.arrival_ns != b.arrival_ns ? a.arrival_ns < b.arrival_ns : a.order < b.order;
    });
    // Samples the first instance gets late (LiveOptions::first_samples_late_s), in arrival order.
    const std::int64_t late_until =
        kEpochNs + std::llround(opt.first_samples_late_s * 1e9) + (first_step - 1) * period;
    if (coord && instance == 0 && now >= late_until) {
      for (const InFlight& f : held_late) {
        if (f.kind == InFlight::kReport) coord->on_report(f.report, late_until);
        if (f.kind == InFlight::kOwn) coord->on_own_state(f.own, late_until);
        if (f.kind == InFlight::kSetpoint) coord->on_setpoint(f.setpoint, late_until);
      }
      held_late.clear();
    }
    std::size_t n = 0;
    for (; n < flight.size() && flight[n].arrival_ns <= now; ++n) {
      const InFlight& f = flight[n];
      bool heard = coord && f.arrival_ns > kEpochNs + (first_step - 1) * period;
      if (heard && instance == 0 && now < late_until) {
        held_late.push_back(f);
        heard = false;
      }
      if (f.kind == InFlight::kReport) {
        if (heard) coord->on_report(f.report, f.arrival_ns);
        run.voyage.position_reports.push_back({f.arrival_ns, f.report.source_time_ns, f.report});
      } else if (f.kind == InFlight::kOwn) {
        if (heard) coord->on_own_state(f.own, f.arrival_ns);
        run.voyage.own_ship_states.push_back({f.arrival_ns, f.own.position.source_time_ns, f.own});
      } else {
        if (heard) coord->on_setpoint(f.setpoint, f.arrival_ns);
        run.voyage.station_setpoints.push_back(
            {f.arrival_ns, f.setpoint.source_time_ns, f.setpoint});
      }
    }
    flight.erase(flight.begin(), flight.begin() + static_cast<std::ptrdiff_t>(n));

    if (!coord) {
      tau.setZero();
    } else {
      step_once(*coord, k, now, first_step, status_seq, tau, run);
    }
    // The plant to the next step; what the sensors and the leader publish meanwhile.
    const double t = static_cast<double>(t_ns) * 1e-9, dt = static_cast<double>(period) * 1e-9;
    for (int i = 0; i < sub; ++i) {
      x = model::step_rk4(plant, x, tau, Eigen::Vector3d::Zero(), model::OceanCurrent{},
                          t + i * dt / sub, dt / sub);
    }
    const std::int64_t t_next = t_ns + period;
    publish_own(t_next);
    if (t_next % kReportPeriodNs == 0) publish_report(t_next);
  }
  for (const auto& r : run.voyage.position_reports) {
    run.late_reports += r.log_time_ns > r.publish_time_ns + period / 2;
  }
  return run;
}

}  // namespace alongside::follower::live
