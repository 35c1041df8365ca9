#include "services/monitor/monitor_core.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/model/angles.h"
#include "services/monitor/json_parts.h"

namespace alongside::monitor {
namespace {

constexpr double kPi = std::numbers::pi;

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
std::int64_t nanoseconds(double s) { return std::llround(s * 1e9); }

std::string ids_text(const std::vector<std::uint32_t>& ids) {
  std::string out;
  for (const std::uint32_t id : ids) out += (out.empty() ? "" : ",") + std::to_string(id);
  return out.empty() ? "none" : out;
}

/// Keys heard at or after since_ns, ascending.
std::vector<std::uint32_t> heard_since(const std::map<std::uint32_t, std::int64_t>& heard,
                                       std::int64_t since_ns) {
  std::vector<std::uint32_t> out;
  for (const auto& [id, at_ns] : heard) {
    if (at_ns >= since_ns) out.push_back(id);
  }
  return out;
}

/// Entries of an ascending deque of times in (after_ns, +inf).
std::size_t count_after(const std::deque<std::int64_t>& times, std::int64_t after_ns) {
  std::size_t n = 0;
  for (auto it = times.rbegin(); it != times.rend() && *it > after_ns; ++it) ++n;
  return n;
}

void check_finite_at_least(const std::string& field, double v, double min, bool strict) {
  if (!std::isfinite(v) || (strict ? !(v > min) : !(v >= min))) {
    throw std::invalid_argument(field + " = " + std::to_string(v) + ": expected " +
                                (strict ? "> " : ">= ") + std::to_string(min) + ", finite");
  }
}

void check_closed(const std::string& field, double v, double lo, double hi, const char* range) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    throw std::invalid_argument(field + " = " + std::to_string(v) + ": expected " + range);
  }
}

}  // namespace

std::string_view topic_key(Topic topic) {
  switch (topic) {
    case Topic::kPositionReport:
      return "position_report";
    case Topic::kStaticVoyageData:
      return "static_voyage_data";
    case Topic::kOwnShipState:
      return "own_ship_state";
    case Topic::kThrustCommand:
      return "thrust_command";
    case Topic::kCoordinationStatus:
      return "coordination_status";
    case Topic::kStationSetpoint:
      return "station_setpoint";
  }
  return "unknown";
}

bool has_liveliness(Topic topic) {
  return topic == Topic::kPositionReport || topic == Topic::kOwnShipState ||
         topic == Topic::kThrustCommand;
}

std::string_view link_role_name(LinkRole role) {
  switch (role) {
    case LinkRole::kLeader:
      return "leader";
    case LinkRole::kVessel:
      return "vessel";
    case LinkRole::kFollower:
      return "follower";
    case LinkRole::kTraffic:
      return "traffic";
  }
  return "unknown";
}

std::string_view link_state_name(LinkState state) {
  switch (state) {
    case LinkState::kOk:
      return "ok";
    case LinkState::kLate:
      return "late";
    case LinkState::kStale:
      return "stale";
    case LinkState::kNone:
      return "none";
  }
  return "none";
}

std::string_view fleet_role_name(FleetRole role) {
  switch (role) {
    case FleetRole::kLeader:
      return "leader";
    case FleetRole::kVessel:
      return "vessel";
    case FleetRole::kTraffic:
      return "traffic";
  }
  return "traffic";
}

void check(const MonitorConfig& c) {
  if (!ais::is_valid_mmsi(c.leader_mmsi)) {
    throw std::invalid_argument("leader_mmsi = " + std::to_string(c.leader_mmsi) +
                                ": expected 9 digits");
  }
  if (!ais::is_valid_mmsi(c.vessel_mmsi)) {
    throw std::invalid_argument("vessel_mmsi = " + std::to_string(c.vessel_mmsi) +
                                ": expected 9 digits");
  }
  if (c.leader_mmsi == c.vessel_mmsi) {
    throw std::invalid_argument("leader_mmsi and vessel_mmsi are both " +
                                std::to_string(c.leader_mmsi));
  }
  check_finite_at_least("stale_after_s", c.stale_after_s, 0.0, true);
  check_finite_at_least("period_s", c.period_s, 0.0, true);
  check_finite_at_least("steady_from_s", c.steady_from_s, 0.0, false);
  check_finite_at_least("min_separation_m", c.min_separation_m, 0.0, false);
  check_closed("reference.distance_m", c.reference.distance_m, 0.0, 1e4, "[0, 10000] m");
  check_closed("reference.bearing_rad", c.reference.bearing_rad, -kPi, kPi, "[-pi, pi] rad");
  check_closed("reference.heading_offset_rad", c.reference.heading_offset_rad, -kPi, kPi,
               "[-pi, pi] rad");
  check_finite_at_least("thrust_limits.surge_n", c.thrust_limits.surge_n, 0.0, true);
  check_finite_at_least("thrust_limits.sway_n", c.thrust_limits.sway_n, 0.0, true);
  check_finite_at_least("thrust_limits.yaw_nm", c.thrust_limits.yaw_nm, 0.0, true);
  for (const auto& [mmsi, hull] : c.hulls) {
    const std::string at = "hulls[" + std::to_string(mmsi) + "]";
    if (!ais::is_valid_mmsi(mmsi)) throw std::invalid_argument(at + ": expected a 9-digit MMSI");
    check_closed(at + ".length_m", hull.length_m, 0.0, 1000.0, "(0, 1000] m");
    check_closed(at + ".beam_m", hull.beam_m, 0.0, 1000.0, "(0, 1000] m");
    if (hull.length_m == 0.0) throw std::invalid_argument(at + ".length_m = 0: expected > 0");
    if (hull.beam_m == 0.0) throw std::invalid_argument(at + ".beam_m = 0: expected > 0");
  }
  check_finite_at_least("cpa_min_m", c.cpa_min_m, 0.0, false);
  check_finite_at_least("tcpa_max_s", c.tcpa_max_s, 0.0, true);
  check_finite_at_least("saturation_alarm_s", c.saturation_alarm_s, 0.0, false);
  check_finite_at_least("alarm_hold_s", c.alarm_hold_s, 0.0, false);
  if (c.max_vessels < 2) {
    throw std::invalid_argument("max_vessels = " + std::to_string(c.max_vessels) +
                                ": expected >= 2 (the leader and the vessel)");
  }
  check_finite_at_least("vessel_timeout_s", c.vessel_timeout_s, 0.0, true);
  check_finite_at_least("cpa_period_s", c.cpa_period_s, 0.0, true);
}

std::optional<Eigen::Vector3d> leader_pose_at(const std::deque<LeaderSample>& history,
                                              std::int64_t time_ns) {
  if (history.empty() || time_ns < history.front().source_time_ns) return std::nullopt;
  const auto interpolate = [time_ns](const LeaderSample& a, const LeaderSample& b) {
    const double span_s = seconds(b.source_time_ns - a.source_time_ns);
    const double frac = seconds(time_ns - a.source_time_ns) / span_s;
    Eigen::Vector3d delta = b.eta_n - a.eta_n;
    delta.z() = model::wrap_to_pi(delta.z());  // the shorter way round, across north too
    return Eigen::Vector3d(a.eta_n + frac * delta);
  };
  const LeaderSample& newest = history.back();
  if (time_ns == newest.source_time_ns) return newest.eta_n;
  if (time_ns > newest.source_time_ns) {
    if (history.size() < 2) return std::nullopt;
    const LeaderSample& previous = history[history.size() - 2];
    const std::int64_t period_ns = newest.source_time_ns - previous.source_time_ns;
    if (period_ns <= 0 || time_ns - newest.source_time_ns > period_ns) return std::nullopt;
    return interpolate(previous, newest);
  }
  // The first sample newer than time_ns; the one before it is at or before time_ns.
  const auto after =
      std::upper_bound(history.begin(), history.end(), time_ns,
                       [](std::int64_t t, const LeaderSample& s) { return t < s.source_time_ns; });
  const LeaderSample& before = *(after - 1);
  if (before.source_time_ns == time_ns) return before.eta_n;
  return interpolate(before, *after);
}

FormationError formation_error(const Eigen::Vector3d& eta_n, const Eigen::Vector3d& eta_m_n,
                               const control::ReferenceOffset& offset) {
  const Eigen::Vector3d x_r = control::reference_pose(eta_m_n, offset);
  const Eigen::Vector3d e_n = eta_n - x_r;
  const double c = std::cos(eta_m_n.z()), s = std::sin(eta_m_n.z());
  FormationError e;
  e.along_m = c * e_n.x() + s * e_n.y();
  e.across_m = -s * e_n.x() + c * e_n.y();
  e.heading_rad = model::wrap_to_pi(e_n.z());
  e.position_error_m = std::hypot(e_n.x(), e_n.y());
  return e;
}

// ---- MonitorCore ---------------------------------------------------------------------------

namespace {
const MonitorConfig& checked(const MonitorConfig& c) {
  check(c);
  return c;
}
}  // namespace

MonitorCore::MonitorCore(const MonitorConfig& config)
    : config_(checked(config)),
      frame_(config.origin),
      reference_(config.reference),
      alarms_(config.alarm_hold_s, config.epoch_unix_ns) {
  // The rows the console shows from the start: the leader's reports, the vessel's states.
  for (const StreamKey k :
       {StreamKey{Topic::kPositionReport, LinkRole::kLeader, config.leader_mmsi},
        StreamKey{Topic::kStaticVoyageData, LinkRole::kLeader, config.leader_mmsi},
        StreamKey{Topic::kOwnShipState, LinkRole::kVessel, config.vessel_mmsi}}) {
    streams_[k].placeholder = true;
  }
}

bool MonitorCore::gate_valid(Topic t, bool valid, std::uint32_t mmsi, std::uint64_t seq,
                             const std::string& error, std::int64_t now_ns,
                             std::vector<LogEvent>& events) {
  TopicState& s = state(t);
  ++s.counts.received;
  prune(now_ns);
  if (!valid) {
    ++s.counts.rejected;
    s.invalid_at_ns.push_back(now_ns);
    if (s.burst == 0) {
      events.push_back({Severity::kWarn, "sample dropped topic=" + std::string(topic_key(t)) +
                                             " reason=invalid mmsi=" + std::to_string(mmsi) +
                                             " sequence_number=" + std::to_string(seq) +
                                             " error=\"" + error +
                                             "\" (counted; the rest of this burst is not logged)"});
    }
    ++s.burst;
    return false;
  }
  if (s.burst > 0) {
    events.push_back({Severity::kInfo, "samples valid again topic=" + std::string(topic_key(t)) +
                                           " invalid_in_burst=" + std::to_string(s.burst)});
    s.burst = 0;
  }
  return true;
}

void MonitorCore::unexpected(Topic t, std::uint32_t mmsi, std::string_view field,
                             std::int64_t now_ns, std::vector<LogEvent>& events) {
  ++state(t).counts.unexpected_mmsi;
  unexpected_heard_ns_[mmsi] = now_ns;
  if (unexpected_logged_.insert(mmsi).second) {
    events.push_back(
        {Severity::kWarn, "sample from unexpected mmsi topic=" + std::string(topic_key(t)) +
                              " field=" + std::string(field) + " mmsi=" + std::to_string(mmsi) +
                              " expected_leader_mmsi=" + std::to_string(config_.leader_mmsi) +
                              " expected_vessel_mmsi=" + std::to_string(config_.vessel_mmsi) +
                              " (counted, dropped; alarm while it lasts)"});
  }
}

void MonitorCore::stream_sample(Stream& s, std::uint64_t lost, std::int64_t source_ns,
                                std::int64_t now_ns,
                                std::optional<std::int64_t> previous_source_ns) {
  ++s.received;
  s.lost += lost;
  s.heard_ns = now_ns;
  if (!s.newest_source_ns || source_ns > *s.newest_source_ns) s.newest_source_ns = source_ns;
  // The report period: the running mean of the first 16 intervals, then an exponential mean
  // (weight 1/16) that follows a change of rate.
  if (previous_source_ns && source_ns > *previous_source_ns) {
    const double dt_s = seconds(source_ns - *previous_source_ns);
    ++s.intervals;
    const double w = 1.0 / static_cast<double>(std::min<std::uint64_t>(s.intervals, 16));
    s.period_s += w * (dt_s - s.period_s);
  }
  const double latency_s = seconds(now_ns - source_ns);
  s.window.emplace_back(now_ns, latency_s);
  s.window_latency_sum_s += latency_s;
  const std::int64_t before_ns = now_ns - nanoseconds(config_.period_s);
  while (!s.window.empty() && s.window.front().first <= before_ns) {
    s.window_latency_sum_s -= s.window.front().second;
    s.window.pop_front();
  }
  if (s.window.empty()) s.window_latency_sum_s = 0.0;
}

void MonitorCore::accept(Topic t, LinkRole role, std::uint64_t key, std::uint64_t seq,
                         std::int64_t source_ns, std::int64_t now_ns) {
  TopicState& s = state(t);
  ++s.counts.accepted;
  s.accepted_at_ns.push_back(now_ns);
  if (!s.newest_source_ns || source_ns > *s.newest_source_ns) s.newest_source_ns = source_ns;
  Stream& link = streams_[StreamKey{t, role, static_cast<std::uint32_t>(key)}];
  const std::optional<std::int64_t> previous = link.newest_source_ns;
  std::uint64_t lost = 0;
  const auto it = s.last_seq.find(key);
  if (it == s.last_seq.end()) {
    s.last_seq.emplace(key, seq);
  } else {
    if (seq > it->second + 1) lost = seq - it->second - 1;
    if (seq != it->second) it->second = seq;  // larger: newer; smaller: a restarted publisher
  }
  s.counts.lost += lost;
  stream_sample(link, lost, source_ns, now_ns, previous);
}

void MonitorCore::follower_heard(std::uint32_t follower_id, std::int64_t now_ns, const char* topic,
                                 std::vector<LogEvent>& events) {
  const std::int64_t since_ns = now_ns - nanoseconds(kPresenceWindowS);
  if (!followers_heard_ns_.contains(follower_id)) {
    std::vector<std::uint32_t> others = heard_since(followers_heard_ns_, since_ns);
    if (others.empty()) {
      events.push_back({Severity::kInfo, "follower heard follower_id=" +
                                             std::to_string(follower_id) + " topic=" + topic});
    } else {
      events.push_back({Severity::kError,
                        "second follower for vessel_mmsi=" + std::to_string(config_.vessel_mmsi) +
                            " follower_id=" + std::to_string(follower_id) +
                            " other_follower_ids=" + ids_text(others) + " topic=" + topic +
                            " (two controllers for one ship; stop one)"});
    }
  }
  followers_heard_ns_[follower_id] = now_ns;
}

void MonitorCore::prune(std::int64_t now_ns) {
  const std::int64_t before_ns = now_ns - nanoseconds(config_.period_s);
  for (TopicState& s : topics_) {
    while (!s.accepted_at_ns.empty() && s.accepted_at_ns.front() <= before_ns) {
      s.accepted_at_ns.pop_front();
    }
    while (!s.invalid_at_ns.empty() && s.invalid_at_ns.front() <= before_ns) {
      s.invalid_at_ns.pop_front();
    }
  }
}

bool MonitorCore::measure(std::int64_t state_time_ns, const Eigen::Vector3d& eta_n) {
  const std::optional<Eigen::Vector3d> x_m = leader_pose_at(leader_history_, state_time_ns);
  if (!x_m) return false;
  FormationSample f;
  f.error = formation_error(eta_n, *x_m, reference_);
  f.separation_m = std::hypot(eta_n.x() - x_m->x(), eta_n.y() - x_m->y());
  f.at_t_s = seconds(state_time_ns - config_.epoch_unix_ns);
  if (!formation_ || f.at_t_s >= formation_->at_t_s) formation_ = f;
  if (!min_separation_ || f.separation_m < min_separation_->separation_m) min_separation_ = f;
  if (state_time_ns >= config_.epoch_unix_ns + nanoseconds(config_.steady_from_s)) {
    ++stat_samples_;
    stat_sum_sq_m2_ += f.error.position_error_m * f.error.position_error_m;
    stat_max_m_ = std::max(stat_max_m_, f.error.position_error_m);
    stat_max_heading_rad_ = std::max(stat_max_heading_rad_, std::abs(f.error.heading_rad));
  }
  return true;
}

// ---- fleet table -----------------------------------------------------------------------------

FleetRole MonitorCore::role_of(std::uint32_t mmsi) const {
  if (mmsi == config_.leader_mmsi) return FleetRole::kLeader;
  if (mmsi == config_.vessel_mmsi) return FleetRole::kVessel;
  return FleetRole::kTraffic;
}

void MonitorCore::expire_fleet(std::int64_t now_ns) {
  const std::int64_t before_ns = now_ns - nanoseconds(config_.vessel_timeout_s);
  while (!fleet_lru_.empty()) {
    const auto it = fleet_.find(fleet_lru_.front());
    if (it->second.heard_ns >= before_ns) break;
    fleet_.erase(it);
    fleet_lru_.pop_front();
    ++fleet_expired_;
  }
}

MonitorCore::FleetEntry& MonitorCore::touch(std::uint32_t mmsi, std::int64_t now_ns) {
  expire_fleet(now_ns);
  auto it = fleet_.find(mmsi);
  if (it == fleet_.end()) {
    if (fleet_.size() >= config_.max_vessels) {
      fleet_.erase(fleet_lru_.front());
      fleet_lru_.pop_front();
      ++fleet_dropped_;
    }
    if (fleet_.empty()) fleet_.reserve(std::min<std::size_t>(config_.max_vessels, 1024));
    it = fleet_.emplace(mmsi, FleetEntry{}).first;
    it->second.row.mmsi = mmsi;
    it->second.row.role = role_of(mmsi);
    it->second.lru = fleet_lru_.insert(fleet_lru_.end(), mmsi);
  } else {
    fleet_lru_.splice(fleet_lru_.end(), fleet_lru_, it->second.lru);
  }
  it->second.heard_ns = std::max(it->second.heard_ns, now_ns);
  return it->second;
}

namespace {

/// A ship's picture from a validated position part; nullopt fields where AIS said n/a. One
/// rotation (meridian convergence) turns both heading and course into the frame's angles.
ShipStatus ship_from(const ais::PositionReport& r, const ais::LocalNedFrame& frame,
                     std::int64_t epoch_unix_ns) {
  ShipStatus ship;
  ship.mmsi = r.mmsi;
  ship.at_t_s = seconds(r.source_time_ns - epoch_unix_ns);
  const ais::Result<ais::PositionFix> fix = ais::decode(r);
  if (!fix) return ship;  // validated before: not expected
  const ais::PositionFix& f = fix.value();
  ship.sog_mps = f.sog_mps;
  if (!f.position) {
    ship.heading_rad = f.heading_rad;
    ship.cog_rad = f.cog_rad;
    return ship;
  }
  ship.lat_deg = f.position->latitude_deg;
  ship.lon_deg = f.position->longitude_deg;
  const Eigen::Vector2d p = frame.to_ned_2d(*f.position);
  ship.north_m = p.x();
  ship.east_m = p.y();
  if (f.heading_rad || f.cog_rad) {
    const Eigen::Matrix3d r_n = frame.rotation_to_frame(*f.position);
    const auto in_frame = [&r_n](double angle_rad) {
      const Eigen::Vector3d d = r_n * Eigen::Vector3d(std::cos(angle_rad), std::sin(angle_rad), 0);
      return ais::wrap_rad_2pi(std::atan2(d.y(), d.x()));
    };
    if (f.heading_rad) ship.heading_rad = in_frame(*f.heading_rad);
    if (f.cog_rad) ship.cog_rad = in_frame(*f.cog_rad);
  }
  return ship;
}

/// Velocity over ground from SOG and COG (NED, m/s); still if the SOG is under kStillSogMps
/// and the course n/a; nullopt if not known.
std::optional<Eigen::Vector2d> ground_velocity(const ShipStatus& ship) {
  if (!ship.sog_mps) return std::nullopt;
  if (ship.cog_rad) return ais::course_velocity_n(*ship.sog_mps, *ship.cog_rad);
  if (*ship.sog_mps < kStillSogMps) return Eigen::Vector2d::Zero();
  return std::nullopt;
}

std::string error_text(const ais::Validation& v) { return v.ok() ? "" : v.error().message(); }

}  // namespace

void MonitorCore::fleet_position(FleetEntry& e, const ais::PositionReport& p,
                                 const ShipStatus& ship,
                                 std::optional<Eigen::Vector2d> velocity_n_mps) {
  if (!e.newest_source_ns || p.source_time_ns > *e.newest_source_ns) {
    e.newest_source_ns = p.source_time_ns;
  }
  if (e.position_ns && p.source_time_ns < *e.position_ns) return;  // an older one: counted only
  e.position_ns = p.source_time_ns;
  FleetVessel& row = e.row;
  row.lat_deg = ship.lat_deg;
  row.lon_deg = ship.lon_deg;
  row.north_m = ship.north_m;
  row.east_m = ship.east_m;
  row.sog_mps = ship.sog_mps;
  row.cog_rad = ship.cog_rad;
  row.heading_rad = ship.heading_rad;
  row.at_t_s = ship.at_t_s;
  row.ais_class = p.ais_class;
  if (p.navigation_status == ais::kNavigationStatusNotAvailable) {
    row.nav_status.reset();
  } else {
    row.nav_status = p.navigation_status;
  }
  e.velocity_n_mps = velocity_n_mps ? velocity_n_mps : ground_velocity(ship);
}

void MonitorCore::fleet_static(FleetEntry& e, const ais::StaticVoyageData& d) {
  if (!e.newest_source_ns || d.source_time_ns > *e.newest_source_ns) {
    e.newest_source_ns = d.source_time_ns;
  }
  FleetVessel& row = e.row;
  row.name = d.name.empty() ? std::nullopt : std::optional<std::string>(d.name);
  row.ship_type = d.ship_type == 0 ? std::nullopt : std::optional<std::uint8_t>(d.ship_type);
  if (const std::optional<ais::HullGeometry> hull = ais::hull_geometry(d)) {
    row.length_m = hull->length_m;
    row.beam_m = hull->beam_m;
  } else {
    row.length_m.reset();
    row.beam_m.reset();
  }
  row.ais_class = d.ais_class;
}

MonitorCore::FleetEntry& MonitorCore::traffic(Topic t, std::uint32_t mmsi, std::uint64_t seq,
                                              std::int64_t source_ns, std::int64_t now_ns) {
  TopicState& ts = state(t);
  ++ts.counts.traffic;
  FleetEntry& e = touch(mmsi, now_ns);
  std::optional<std::uint64_t>& last = t == Topic::kPositionReport ? e.seq_position : e.seq_static;
  std::uint64_t lost = 0;
  if (last && seq > *last + 1) lost = seq - *last - 1;
  if (!last || seq != *last) last = seq;
  ts.counts.traffic_lost += lost;
  // The period of the traffic row: intervals of each vessel's own reports.
  const std::optional<std::int64_t> previous =
      t == Topic::kPositionReport ? e.position_ns : std::optional<std::int64_t>();
  stream_sample(streams_[StreamKey{t, LinkRole::kTraffic, 0}], lost, source_ns, now_ns, previous);
  return e;
}

std::vector<LogEvent> MonitorCore::on_sample(const ais::PositionReport& report,
                                             std::int64_t now_ns) {
  std::vector<LogEvent> events;
  const ais::Validation v = ais::validate(report);
  if (!gate_valid(Topic::kPositionReport, v.ok(), report.mmsi, report.sequence_number,
                  error_text(v), now_ns, events)) {
    return events;
  }
  const FleetRole role = role_of(report.mmsi);
  if (role == FleetRole::kTraffic) {
    FleetEntry& e = traffic(Topic::kPositionReport, report.mmsi, report.sequence_number,
                            report.source_time_ns, now_ns);
    fleet_position(e, report, ship_from(report, frame_, config_.epoch_unix_ns), std::nullopt);
    return events;
  }
  accept(Topic::kPositionReport, role == FleetRole::kLeader ? LinkRole::kLeader : LinkRole::kVessel,
         report.mmsi, report.sequence_number, report.source_time_ns, now_ns);
  ShipStatus ship = ship_from(report, frame_, config_.epoch_unix_ns);
  fleet_position(touch(report.mmsi, now_ns), report, ship, std::nullopt);
  if (role != FleetRole::kLeader) return events;  // the vessel's own AIS: its fleet row only
  if (leader_ && report.source_time_ns < leader_report_ns_.value_or(0)) return events;
  leader_report_ns_ = report.source_time_ns;
  if (const auto it = names_.find(report.mmsi); it != names_.end()) ship.name = it->second;
  leader_ = ship;
  if (ship.north_m && ship.heading_rad) {
    const LeaderSample sample{report.source_time_ns,
                              Eigen::Vector3d(*ship.north_m, *ship.east_m, *ship.heading_rad)};
    if (!leader_history_.empty() &&
        leader_history_.back().source_time_ns == sample.source_time_ns) {
      leader_history_.back() = sample;
    } else {
      leader_history_.push_back(sample);
    }
    if (leader_history_.size() > kLeaderHistory) leader_history_.pop_front();
    // States that were too far ahead of the previous report and are bracketed now.
    while (!pending_states_.empty() &&
           pending_states_.front().source_time_ns <= sample.source_time_ns) {
      if (!measure(pending_states_.front().source_time_ns, pending_states_.front().eta_n)) {
        ++skipped_;
      }
      pending_states_.pop_front();
    }
  }
  return events;
}

std::vector<LogEvent> MonitorCore::on_sample(const ais::StaticVoyageData& data,
                                             std::int64_t now_ns) {
  std::vector<LogEvent> events;
  const ais::Validation v = ais::validate(data);
  if (!gate_valid(Topic::kStaticVoyageData, v.ok(), data.mmsi, data.sequence_number, error_text(v),
                  now_ns, events)) {
    return events;
  }
  const FleetRole role = role_of(data.mmsi);
  if (role == FleetRole::kTraffic) {
    fleet_static(traffic(Topic::kStaticVoyageData, data.mmsi, data.sequence_number,
                         data.source_time_ns, now_ns),
                 data);
    return events;
  }
  accept(Topic::kStaticVoyageData,
         role == FleetRole::kLeader ? LinkRole::kLeader : LinkRole::kVessel, data.mmsi,
         data.sequence_number, data.source_time_ns, now_ns);
  fleet_static(touch(data.mmsi, now_ns), data);
  const std::optional<std::string> name =
      data.name.empty() ? std::nullopt : std::optional<std::string>(data.name);
  if (name) {
    names_[data.mmsi] = *name;
  } else {
    names_.erase(data.mmsi);
  }
  if (leader_ && leader_->mmsi == data.mmsi) leader_->name = name;
  if (vessel_ && vessel_->mmsi == data.mmsi) vessel_->name = name;
  return events;
}

std::vector<LogEvent> MonitorCore::on_sample(const ais::OwnShipState& state_in,
                                             std::int64_t now_ns) {
  std::vector<LogEvent> events;
  const ais::PositionReport& p = state_in.position;
  const ais::Validation v = ais::validate(state_in);
  if (!gate_valid(Topic::kOwnShipState, v.ok(), p.mmsi, p.sequence_number, error_text(v), now_ns,
                  events)) {
    return events;
  }
  if (p.mmsi != config_.vessel_mmsi) {
    unexpected(Topic::kOwnShipState, p.mmsi, "mmsi", now_ns, events);
    return events;
  }
  accept(Topic::kOwnShipState, LinkRole::kVessel, p.mmsi, p.sequence_number, p.source_time_ns,
         now_ns);
  ShipStatus ship = ship_from(p, frame_, config_.epoch_unix_ns);
  // The fleet row's velocity: over ground if given, else the measured body velocity rotated by
  // the heading.
  std::optional<Eigen::Vector2d> velocity = ground_velocity(ship);
  if (!velocity && state_in.linear_velocity_valid && ship.heading_rad) {
    const double c = std::cos(*ship.heading_rad), s = std::sin(*ship.heading_rad);
    velocity = Eigen::Vector2d(c * state_in.surge_mps - s * state_in.sway_mps,
                               s * state_in.surge_mps + c * state_in.sway_mps);
  }
  fleet_position(touch(p.mmsi, now_ns), p, ship, velocity);
  if (const auto it = names_.find(p.mmsi); it != names_.end()) ship.name = it->second;
  ship.stale =
      p.navigation_status == static_cast<std::uint8_t>(ais::NavigationStatus::kNotUnderCommand);
  if (!vessel_ || ship.at_t_s >= vessel_->at_t_s) vessel_ = ship;  // the picture: newest only
  if (ship.north_m && ship.heading_rad) {
    const Eigen::Vector3d eta_n(*ship.north_m, *ship.east_m, *ship.heading_rad);
    if (!measure(p.source_time_ns, eta_n)) {
      if (!leader_history_.empty() && p.source_time_ns > leader_history_.back().source_time_ns) {
        pending_states_.push_back({p.source_time_ns, eta_n});  // wait for the bracketing report
        if (pending_states_.size() > kPendingStates) {
          pending_states_.pop_front();
          ++skipped_;
        }
      } else {
        ++skipped_;  // no leader yet, or older than the history
      }
    }
  }
  return events;
}

std::vector<LogEvent> MonitorCore::on_sample(const ais::ThrustCommand& command,
                                             std::int64_t now_ns) {
  std::vector<LogEvent> events;
  const ais::Validation v = ais::validate(command);
  if (!gate_valid(Topic::kThrustCommand, v.ok(), command.vessel_mmsi, command.sequence_number,
                  error_text(v), now_ns, events)) {
    return events;
  }
  if (command.vessel_mmsi != config_.vessel_mmsi) {
    unexpected(Topic::kThrustCommand, command.vessel_mmsi, "vessel_mmsi", now_ns, events);
    return events;
  }
  accept(Topic::kThrustCommand, LinkRole::kFollower, command.follower_id, command.sequence_number,
         command.source_time_ns, now_ns);
  follower_heard(command.follower_id, now_ns, "thrust_command", events);
  command_followers_ns_[command.follower_id] = now_ns;
  if (!last_command_ || command.source_time_ns >= last_command_source_ns_) {
    LastCommand last;
    last.follower_id = command.follower_id;
    last.force_x_n = command.force_x_n;
    last.force_y_n = command.force_y_n;
    last.moment_z_nm = command.moment_z_nm;
    if (command.leader_report_time_ns > 0) {
      last.leader_report_age_s = seconds(command.source_time_ns - command.leader_report_time_ns);
    }
    last_command_ = last;
    last_command_source_ns_ = command.source_time_ns;
    // At the vessel's limits (within 1e-6 of them): saturated on that axis.
    const model::ThrustLimits& l = config_.thrust_limits;
    constexpr double kAtLimit = 1.0 - 1e-6;
    std::string axes;
    if (std::abs(command.force_x_n) >= kAtLimit * l.surge_n) axes += "x";
    if (std::abs(command.force_y_n) >= kAtLimit * l.sway_n) axes += axes.empty() ? "y" : ",y";
    if (std::abs(command.moment_z_nm) >= kAtLimit * l.yaw_nm) axes += axes.empty() ? "z" : ",z";
    SaturationRun& run = command_saturation_;
    if (axes.empty()) {
      run.since_ns.reset();
    } else if (!run.since_ns) {
      run.since_ns = command.source_time_ns;
    }
    run.newest_ns = command.source_time_ns;
    run.seen = true;
    run.axes = axes;
  }
  return events;
}

std::vector<LogEvent> MonitorCore::on_sample(const ais::CoordinationStatus& status,
                                             std::int64_t now_ns) {
  std::vector<LogEvent> events;
  const ais::Validation v = ais::validate(status);
  if (!gate_valid(Topic::kCoordinationStatus, v.ok(), status.vessel_mmsi, status.sequence_number,
                  error_text(v), now_ns, events)) {
    return events;
  }
  if (status.vessel_mmsi != config_.vessel_mmsi) {
    unexpected(Topic::kCoordinationStatus, status.vessel_mmsi, "vessel_mmsi", now_ns, events);
    return events;
  }
  if (status.leader_mmsi != config_.leader_mmsi) {
    unexpected(Topic::kCoordinationStatus, status.leader_mmsi, "leader_mmsi", now_ns, events);
    return events;
  }
  accept(Topic::kCoordinationStatus, LinkRole::kFollower, status.follower_id,
         status.sequence_number, status.source_time_ns, now_ns);
  follower_heard(status.follower_id, now_ns, "coordination_status", events);
  if (!follower_ || status.source_time_ns >= follower_->status.source_time_ns) {
    follower_ = FollowerStatus{status, 0.0};
    reference_ = control::ReferenceOffset{status.reference_distance_m, status.reference_bearing_rad,
                                          status.reference_heading_offset_rad};
    std::string axes;
    for (const auto& [flag, name] :
         {std::pair{status.saturated_x, "x"}, std::pair{status.saturated_y, "y"},
          std::pair{status.saturated_z, "z"}}) {
      if (flag) axes += (axes.empty() ? "" : ",") + std::string(name);
    }
    SaturationRun& run = status_saturation_;
    if (axes.empty()) {
      run.since_ns.reset();
    } else if (!run.since_ns) {
      run.since_ns = status.source_time_ns;
    }
    run.newest_ns = status.source_time_ns;
    run.seen = true;
    run.axes = axes;
    // Outliers: the follower's reports_rejected rising (a new follower_id starts a new count).
    if (rejected_follower_ == status.follower_id && status.reports_rejected > rejected_baseline_) {
      rejected_rose_ns_ = now_ns;
      rejected_rise_ = status.reports_rejected - rejected_baseline_;
    }
    rejected_follower_ = status.follower_id;
    rejected_baseline_ = status.reports_rejected;
  }
  return events;
}

std::vector<LogEvent> MonitorCore::on_sample(const ais::StationSetpoint& setpoint,
                                             std::int64_t now_ns) {
  std::vector<LogEvent> events;
  const ais::Validation v = ais::validate(setpoint);
  if (!gate_valid(Topic::kStationSetpoint, v.ok(), setpoint.vessel_mmsi, setpoint.sequence_number,
                  error_text(v), now_ns, events)) {
    return events;
  }
  if (setpoint.vessel_mmsi != config_.vessel_mmsi) {
    unexpected(Topic::kStationSetpoint, setpoint.vessel_mmsi, "vessel_mmsi", now_ns, events);
    return events;
  }
  if (setpoint.leader_mmsi != config_.leader_mmsi) {
    unexpected(Topic::kStationSetpoint, setpoint.leader_mmsi, "leader_mmsi", now_ns, events);
    return events;
  }
  accept(Topic::kStationSetpoint, LinkRole::kVessel, setpoint.vessel_mmsi, setpoint.sequence_number,
         setpoint.source_time_ns, now_ns);
  return events;
}

// ---- snapshot ------------------------------------------------------------------------------

void MonitorCore::run_cpa(std::int64_t now_ns) {
  cpa_evaluated_ns_ = now_ns;
  cpa_pairs_.clear();
  cpa_stats_ = {};
  const double cpa_min_m = config_.effective_cpa_min_m();
  if (!(cpa_min_m > 0.0)) return;
  std::vector<CpaTrack> tracks;
  tracks.reserve(fleet_.size());
  for (const auto& [mmsi, e] : fleet_) {
    if (!e.row.north_m || !e.row.east_m || !e.velocity_n_mps || !e.position_ns) continue;
    // Dead-reckoned from the report's time to now.
    const double dt_s = seconds(now_ns - *e.position_ns);
    tracks.push_back({mmsi,
                      Eigen::Vector2d(*e.row.north_m, *e.row.east_m) + *e.velocity_n_mps * dt_s,
                      *e.velocity_n_mps});
  }
  CpaSearch search;
  search.cpa_min_m = cpa_min_m;
  search.tcpa_max_s = config_.tcpa_max_s;
  search.excluded = std::pair{config_.leader_mmsi, config_.vessel_mmsi};
  cpa_pairs_ = dangerous_pairs(tracks, search, &cpa_stats_);
}

std::vector<AlarmCondition> MonitorCore::conditions(std::int64_t now_ns,
                                                    const std::string& invalid_detail) {
  std::vector<AlarmCondition> out;
  const auto add = [&out](AlarmKind k, std::string detail, std::string subject = {},
                          bool latching = true) {
    out.push_back({k, std::move(subject), std::move(detail), latching});
  };
  const std::int64_t presence_ns = now_ns - nanoseconds(kPresenceWindowS);
  if (const auto present = heard_since(followers_heard_ns_, presence_ns); present.size() >= 2) {
    add(AlarmKind::kSecondFollower, "follower_ids=" + ids_text(present) +
                                        " vessel_mmsi=" + std::to_string(config_.vessel_mmsi));
  }
  if (const auto present = heard_since(unexpected_heard_ns_, presence_ns); !present.empty()) {
    add(AlarmKind::kUnexpectedMmsi, "mmsis=" + ids_text(present));
  }
  if (!invalid_detail.empty()) add(AlarmKind::kInvalidSamples, invalid_detail);
  char text[160];
  if (leader_report_ns_) {
    const double age_s = seconds(now_ns - *leader_report_ns_);
    if (age_s > config_.stale_after_s) {
      std::snprintf(text, sizeof text, "leader report_age_s=%.3f > %.3f", age_s,
                    config_.stale_after_s);
      add(AlarmKind::kReportGap, text);
    }
  } else if (seconds(now_ns - config_.start_unix_ns) > config_.stale_after_s) {
    add(AlarmKind::kReportGap, "no leader report yet");
  }
  if (vessel_ && vessel_->stale.value_or(false)) {
    add(AlarmKind::kCommandsStale, "vessel navigation_status=2 (not under command)");
  }
  if (follower_ && follower_->status.mode == ais::CoordinationMode::kSafe) {
    std::snprintf(text, sizeof text, "follower_id=%u report_age_s=%.3f",
                  follower_->status.follower_id, follower_->status.report_age_s);
    add(AlarmKind::kFollowerSafe, text);
  }
  if (config_.min_separation_m > 0.0 && formation_ &&
      formation_->separation_m < config_.min_separation_m) {
    std::snprintf(text, sizeof text, "separation_m=%.3f < %.3f at_t_s=%.3f",
                  formation_->separation_m, config_.min_separation_m, formation_->at_t_s);
    add(AlarmKind::kSeparationLow, text);
  }
  // Thrust saturated: the newest sample of a source (fresh: within stale_after_s) saturated,
  // and every sample of that source since more than saturation_alarm_s ago too.
  std::string saturated;
  for (const auto& [run, source] : {std::pair{&status_saturation_, "coordination_status"},
                                    std::pair{&command_saturation_, "thrust_command"}}) {
    if (!run->seen || !run->since_ns) continue;
    if (seconds(now_ns - run->newest_ns) > config_.stale_after_s) continue;
    const double for_s = seconds(now_ns - *run->since_ns);
    if (for_s <= config_.saturation_alarm_s) continue;
    std::snprintf(text, sizeof text, "%ssource=%s axes=%s for_s=%.1f > %.1f",
                  saturated.empty() ? "" : " ", source, run->axes.c_str(), for_s,
                  config_.saturation_alarm_s);
    saturated += text;
  }
  if (!saturated.empty()) add(AlarmKind::kThrustSaturated, saturated);
  // CPA: the closest kMaxCpaAlarms pairs of the newest search.
  for (std::size_t i = 0; i < cpa_pairs_.size() && i < kMaxCpaAlarms; ++i) {
    const CpaPair& p = cpa_pairs_[i];
    std::snprintf(text, sizeof text, "cpa_m=%.2f < %.2f tcpa_s=%.1f range_m=%.2f", p.cpa.cpa_m,
                  config_.effective_cpa_min_m(), p.cpa.tcpa_s, p.range_m);
    // Latching only when a formation ship is in the pair; traffic-traffic CPAs are advisory.
    const bool formation = p.mmsi_a == config_.leader_mmsi || p.mmsi_a == config_.vessel_mmsi ||
                           p.mmsi_b == config_.leader_mmsi || p.mmsi_b == config_.vessel_mmsi;
    add(AlarmKind::kCpa, text, std::to_string(p.mmsi_a) + "-" + std::to_string(p.mmsi_b),
        formation);
  }
  if (rejected_rose_ns_ && seconds(now_ns - *rejected_rose_ns_) <= config_.alarm_hold_s) {
    std::snprintf(
        text, sizeof text, "follower_id=%u reports_rejected=%llu rose_by=%llu at_t_s=%.3f",
        rejected_follower_.value_or(0), static_cast<unsigned long long>(rejected_baseline_),
        static_cast<unsigned long long>(rejected_rise_),
        seconds(*rejected_rose_ns_ - config_.epoch_unix_ns));
    add(AlarmKind::kOutliersRejected, text);
  }
  return out;
}

std::vector<LinkRow> MonitorCore::link_rows(std::int64_t now_ns) {
  std::vector<LinkRow> rows;
  const std::int64_t expire_ns = now_ns - nanoseconds(config_.vessel_timeout_s);
  const std::int64_t window_ns = now_ns - nanoseconds(config_.period_s);
  for (auto it = streams_.begin(); it != streams_.end();) {
    Stream& st = it->second;
    if (!st.placeholder && st.heard_ns < expire_ns) {
      it = streams_.erase(it);
      continue;
    }
    while (!st.window.empty() && st.window.front().first <= window_ns) {
      st.window_latency_sum_s -= st.window.front().second;
      st.window.pop_front();
    }
    if (st.window.empty()) st.window_latency_sum_s = 0.0;
    const StreamKey& k = it->first;
    const std::size_t ti = static_cast<std::size_t>(k.topic);
    LinkRow r;
    r.topic = k.topic;
    r.key = k.key;
    r.role = k.role;
    r.received = st.received;
    r.lost = st.lost;
    r.loss_fraction = st.received + st.lost > 0 ? static_cast<double>(st.lost) /
                                                      static_cast<double>(st.received + st.lost)
                                                : 0.0;
    r.rate_hz = static_cast<double>(st.window.size()) / config_.period_s;
    r.deadline_missed = link_[ti].deadline_missed;
    if (has_liveliness(k.topic)) r.alive_writers = link_[ti].alive_writers;
    if (!st.window.empty()) {
      r.latency_s = st.window_latency_sum_s / static_cast<double>(st.window.size());
    }
    if (st.newest_source_ns) r.age_s = seconds(now_ns - *st.newest_source_ns);
    if (st.intervals > 0) r.period_s = st.period_s;
    if (!r.age_s) {
      r.state = LinkState::kNone;
    } else if (k.topic == Topic::kStaticVoyageData || k.topic == Topic::kStationSetpoint) {
      r.state = LinkState::kOk;  // sent once or on demand: no period to be late against
    } else {
      const double period_s = r.period_s.value_or(0.0);
      const double stale_s = std::max(config_.stale_after_s, 3.0 * period_s);
      if (*r.age_s > stale_s) {
        r.state = LinkState::kStale;
      } else if (period_s > 0.0 && *r.age_s > 1.5 * period_s) {
        r.state = LinkState::kLate;
      } else {
        r.state = LinkState::kOk;
      }
    }
    rows.push_back(r);
    ++it;
  }
  return rows;
}

Snapshot MonitorCore::snapshot(std::int64_t now_ns, bool with_fleet) {
  Snapshot s;
  s.unix_ns = now_ns;
  s.t_s = seconds(now_ns - config_.epoch_unix_ns);
  const std::int64_t period_ns = nanoseconds(config_.period_s);
  const std::int64_t window_start_ns = now_ns - period_ns;
  std::string invalid_detail;
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    const TopicState& t = topics_[i];
    TopicStatus& out = s.topics[i];
    out = t.counts;
    out.rate_hz =
        static_cast<double>(count_after(t.accepted_at_ns, window_start_ns)) / config_.period_s;
    if (t.newest_source_ns) out.age_s = seconds(now_ns - *t.newest_source_ns);
    out.dds_lost = link_[i].dds_lost;
    out.deadline_missed = link_[i].deadline_missed;
    out.alive_writers = link_[i].alive_writers;
    s.rejected_total += t.counts.rejected + t.counts.unexpected_mmsi;
    if (const std::size_t n = count_after(t.invalid_at_ns, window_start_ns); n > 0) {
      invalid_detail += (invalid_detail.empty() ? "" : " ") +
                        std::string(topic_key(static_cast<Topic>(i))) + "=" + std::to_string(n);
    }
  }
  s.leader = leader_;
  s.vessel = vessel_;
  if (follower_) {
    s.follower = follower_;
    s.follower->age_s = seconds(now_ns - follower_->status.source_time_ns);
  }
  s.formation = formation_;
  s.formation_stats.since_t_s = config_.steady_from_s;
  s.formation_stats.samples = stat_samples_;
  s.formation_stats.skipped = skipped_;
  if (stat_samples_ > 0) {
    s.formation_stats.rms_position_error_m =
        std::sqrt(stat_sum_sq_m2_ / static_cast<double>(stat_samples_));
    s.formation_stats.max_position_error_m = stat_max_m_;
    s.formation_stats.max_abs_heading_error_rad = stat_max_heading_rad_;
  }
  if (min_separation_) {
    s.formation_stats.min_separation_m = min_separation_->separation_m;
    s.formation_stats.min_separation_at_t_s = min_separation_->at_t_s;
  }
  const TopicStatus& commands = s.topics[static_cast<std::size_t>(Topic::kThrustCommand)];
  s.commands.received = commands.received;
  s.commands.accepted = commands.accepted;
  const std::int64_t presence_ns = now_ns - nanoseconds(kPresenceWindowS);
  s.commands.followers = heard_since(command_followers_ns_, presence_ns);
  if (last_command_) {
    s.commands.last = last_command_;
    s.commands.last->age_s = seconds(now_ns - last_command_source_ns_);
    s.thrust =
        ThrustStatus{last_command_->force_x_n, last_command_->force_y_n, last_command_->moment_z_nm,
                     s.commands.last->age_s, config_.thrust_limits};
  }
  s.reference = reference_;

  // x_r now: the leader pose at now (interpolated or extrapolated by at most one period), else
  // the newest report's.
  if (!leader_history_.empty()) {
    const Eigen::Vector3d x_m =
        leader_pose_at(leader_history_, now_ns).value_or(leader_history_.back().eta_n);
    const Eigen::Vector3d x_r = control::reference_pose(x_m, reference_);
    s.reference_point = ReferencePoint{x_r.x(), x_r.y(), ais::wrap_rad_2pi(x_r.z())};
  }
  // The follower's leader estimate, in the frame.
  if (follower_ && follower_->status.leader_estimate_valid) {
    const ais::CoordinationStatus& st = follower_->status;
    const ais::GeoPoint p{st.leader_estimate_latitude_deg, st.leader_estimate_longitude_deg};
    const Eigen::Vector2d p_n = frame_.to_ned_2d(p);
    const double psi =
        ais::wrap_rad_2pi(frame_.heading_in_frame(p, st.leader_estimate_heading_rad));
    const double c = std::cos(psi), sn = std::sin(psi);
    LeaderEstimate e;
    e.north_m = p_n.x();
    e.east_m = p_n.y();
    e.heading_rad = psi;
    e.velocity_north_mps = c * st.leader_surge_mps - sn * st.leader_sway_mps;
    e.velocity_east_mps = sn * st.leader_surge_mps + c * st.leader_sway_mps;
    e.yaw_rate_radps = st.leader_yaw_rate_radps;
    e.at_t_s = seconds(st.source_time_ns - config_.epoch_unix_ns);
    s.estimate = e;
  }

  // Fleet: expire, CPA (at most once per cpa_period_s, or if the clock went back), rows.
  expire_fleet(now_ns);
  if (!cpa_evaluated_ns_ || now_ns - *cpa_evaluated_ns_ >= nanoseconds(config_.cpa_period_s) ||
      now_ns < *cpa_evaluated_ns_) {
    run_cpa(now_ns);
  }
  s.cpa_stats = cpa_stats_;
  s.fleet_count = fleet_.size();
  s.fleet_dropped = fleet_dropped_;
  s.fleet_expired = fleet_expired_;
  if (with_fleet) {
    std::vector<const FleetEntry*> by_mmsi;
    by_mmsi.reserve(fleet_.size());
    for (const auto& [mmsi, e] : fleet_) by_mmsi.push_back(&e);
    std::sort(by_mmsi.begin(), by_mmsi.end(),
              [](const FleetEntry* a, const FleetEntry* b) { return a->row.mmsi < b->row.mmsi; });
    s.fleet.reserve(by_mmsi.size());
    for (const FleetEntry* e : by_mmsi) {
      FleetVessel& row = s.fleet.emplace_back(e->row);
      if (e->newest_source_ns) row.age_s = seconds(now_ns - *e->newest_source_ns);
      if (const auto hull = config_.hulls.find(row.mmsi); hull != config_.hulls.end()) {
        row.length_m = hull->second.length_m;
        row.beam_m = hull->second.beam_m;
      }
    }
  }
  s.links = link_rows(now_ns);

  alarms_.update(conditions(now_ns, invalid_detail), now_ns);
  s.alarms = alarms_.listed();
  return s;
}

// ---- alarm log -------------------------------------------------------------------------------

namespace {
std::string alarm_text(const char* what, const Alarm& a) {
  return std::string("alarm ") + what + " kind=" + std::string(alarm_name(a.kind)) + " id=" + a.id;
}
constexpr std::size_t kAlarmLogMemory = 4096;
}  // namespace

std::vector<LogEvent> AlarmLog::update(const std::vector<Alarm>& listed) {
  std::vector<LogEvent> events;
  std::set<std::string> now_listed;
  char at[48];
  for (const Alarm& a : listed) {
    now_listed.insert(a.id);
    auto it = seen_.find(a.id);
    const bool known = it != seen_.end() && it->second.raised_t_s == a.raised_t_s;
    if (!known) {
      events.push_back({Severity::kWarn, alarm_text("raised", a) +
                                             " severity=" + std::string(severity_name(a.severity)) +
                                             " detail=\"" + a.detail + "\""});
      if (!a.active) events.push_back({Severity::kInfo, alarm_text("cleared", a)});
    } else {
      const Seen& was = it->second;
      if (was.active && !a.active) events.push_back({Severity::kInfo, alarm_text("cleared", a)});
      if (!was.active && a.active) {
        events.push_back({Severity::kInfo, alarm_text("active again", a) +
                                               " (within the hold: the same alarm) detail=\"" +
                                               a.detail + "\""});
      }
    }
    if (a.acked && (!known || !it->second.acked)) {
      std::snprintf(at, sizeof at, " at_t_s=%.3f", a.acked_at_t_s.value_or(0.0));
      events.push_back({Severity::kInfo, alarm_text("acknowledged", a) + at});
    }
    seen_[a.id] = Seen{a.kind, a.raised_t_s, a.active, a.acked, true};
  }
  // Gone from the list: cleared and acknowledged; log what it had not shown.
  for (auto& [id, was] : seen_) {
    if (!was.listed || now_listed.contains(id)) continue;
    Alarm a;
    a.kind = was.kind;
    a.id = id;
    if (was.active) events.push_back({Severity::kInfo, alarm_text("cleared", a)});
    if (!was.acked) events.push_back({Severity::kInfo, alarm_text("acknowledged", a)});
    was.listed = false;
    was.active = false;
    was.acked = true;
    gone_.push_back(id);
  }
  // Remember gone alarms for a return within the hold, but not for ever.
  while (gone_.size() > kAlarmLogMemory) {
    const auto it = seen_.find(gone_.front());
    if (it != seen_.end() && !it->second.listed) seen_.erase(it);
    gone_.pop_front();
  }
  return events;
}

// ---- renderings ---------------------------------------------------------------------------

std::string to_json_line(const Snapshot& s, LineType type) {
  using json_parts::json;
  using json_parts::or_null;
  json j;
  j["type"] = type == LineType::kFinal ? "final" : "status";
  j["t_s"] = s.t_s;
  j["unix_ns"] = s.unix_ns;
  json topics = json::object();
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    const TopicStatus& t = s.topics[i];
    topics[std::string(topic_key(static_cast<Topic>(i)))] = {{"received", t.received},
                                                             {"accepted", t.accepted},
                                                             {"rejected", t.rejected},
                                                             {"unexpected_mmsi", t.unexpected_mmsi},
                                                             {"lost", t.lost},
                                                             {"rate_hz", t.rate_hz},
                                                             {"age_s", or_null(t.age_s)},
                                                             {"dds_lost", t.dds_lost},
                                                             {"deadline_missed", t.deadline_missed},
                                                             {"alive_writers", t.alive_writers},
                                                             {"traffic", t.traffic},
                                                             {"traffic_lost", t.traffic_lost}};
  }
  j["topics"] = std::move(topics);
  j["rejected_total"] = s.rejected_total;
  j["leader"] = json_parts::ship(s.leader, false, std::nullopt);
  j["vessel"] = json_parts::ship(s.vessel, true, std::nullopt);
  j["follower"] = s.follower ? json_parts::follower(*s.follower) : json(nullptr);
  j["formation"] = json_parts::formation(s.formation);
  j["formation_stats"] = json_parts::formation_stats(s.formation_stats);
  j["reference"] = json_parts::offset(s.reference);
  json last = nullptr;
  if (s.commands.last) {
    const LastCommand& c = *s.commands.last;
    last = {{"follower_id", c.follower_id},
            {"force_x_n", c.force_x_n},
            {"force_y_n", c.force_y_n},
            {"moment_z_nm", c.moment_z_nm},
            {"age_s", c.age_s},
            {"leader_report_age_s", or_null(c.leader_report_age_s)}};
  }
  j["commands"] = {{"received", s.commands.received},
                   {"accepted", s.commands.accepted},
                   {"followers", s.commands.followers},
                   {"last", std::move(last)}};
  // Active alarms only (the stream's `alarms` has always meant "active now").
  json alarms = json::array();
  for (const Alarm& a : s.alarms) {
    if (!a.active) continue;
    json x = {{"kind", alarm_name(a.kind)}, {"detail", a.detail}};
    x.update(json_parts::alarm(a));
    alarms.push_back(std::move(x));
  }
  j["alarms"] = std::move(alarms);
  j["fleet_count"] = s.fleet_count;
  j["fleet_dropped"] = s.fleet_dropped;
  j["fleet_expired"] = s.fleet_expired;
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

namespace {
std::string fmt(const char* format, double v) {
  char text[64];
  std::snprintf(text, sizeof text, format, v);
  return text;
}
template <typename T>
std::string opt(const char* format, const std::optional<T>& v, double scale = 1.0) {
  return v ? fmt(format, static_cast<double>(*v) * scale) : std::string("n/a");
}
std::string ship_line(const char* label, const std::optional<ShipStatus>& ship) {
  if (!ship) return std::string(label) + "  not seen\n";
  std::string out = std::string(label) + "  " + std::to_string(ship->mmsi) + " " +
                    ship->name.value_or("(no name)") + "  N " + opt("%.2f", ship->north_m) +
                    " m  E " + opt("%.2f", ship->east_m) + " m  hdg " +
                    opt("%.2f", ship->heading_rad, 180.0 / kPi) + " deg  sog " +
                    opt("%.3f", ship->sog_mps) + " m/s  at " + fmt("%.2f", ship->at_t_s) + " s";
  if (ship->stale.value_or(false)) out += "  [NOT UNDER COMMAND]";
  return out + "\n";
}
}  // namespace

std::string render_display(const Snapshot& s, bool ansi) {
  constexpr double kMm = 1e3, kDeg = 180.0 / kPi;
  std::size_t active = 0;
  for (const Alarm& a : s.alarms) active += a.active ? 1 : 0;
  std::ostringstream o;
  o << "alongside-monitor  t " << fmt("%.2f", s.t_s) << " s  rejected_total " << s.rejected_total
    << "  alarms " << active << "\n";
  o << ship_line("leader  ", s.leader);
  o << ship_line("vessel  ", s.vessel);
  if (s.follower) {
    const ais::CoordinationStatus& f = s.follower->status;
    o << "follower  " << f.follower_id << " " << ais::coordination_mode_name(f.mode) << " "
      << ais::scheme_name(f.scheme) << "/" << ais::feedback_name(f.feedback) << "  along "
      << fmt("%.1f", f.along_error_m * kMm) << " mm  across " << fmt("%.1f", f.across_error_m * kMm)
      << " mm  hdg " << fmt("%.3f", f.heading_error_rad * kDeg) << " deg  report age "
      << fmt("%.2f", f.report_age_s) << " s  reports " << f.reports_received << "/"
      << f.reports_rejected << "/" << f.reports_lost << " (recv/rej/lost)  deadline missed "
      << f.reports_deadline_missed << "  leader " << (f.leader_alive ? "alive" : "NOT ALIVE")
      << "  commands " << f.commands_sent << "  sat " << fmt("%.0f", f.saturation_fraction * 100.0)
      << " %" << (f.broken_away ? "  [BROKEN AWAY]" : "")
      << (f.separation_alarm ? "  [TOO CLOSE TO " + std::to_string(f.nearest_follower_mmsi) + "]"
                             : "")
      << (f.pair_failed ? "  [PAIR FAILED]" : "") << "\n";
  } else {
    o << "follower  not seen\n";
  }
  if (s.formation) {
    const FormationError& e = s.formation->error;
    o << "formation (monitor)  along " << fmt("%.1f", e.along_m * kMm) << " mm  across "
      << fmt("%.1f", e.across_m * kMm) << " mm  hdg " << fmt("%.3f", e.heading_rad * kDeg)
      << " deg  |e| " << fmt("%.1f", e.position_error_m * kMm) << " mm  separation "
      << fmt("%.3f", s.formation->separation_m) << " m  at " << fmt("%.2f", s.formation->at_t_s)
      << " s\n";
  } else {
    o << "formation (monitor)  not measured yet\n";
  }
  const FormationStats& st = s.formation_stats;
  o << "since " << fmt("%.1f", st.since_t_s) << " s  n " << st.samples << "  rms |e| "
    << opt("%.1f", st.rms_position_error_m, kMm) << " mm  max |e| "
    << opt("%.1f", st.max_position_error_m, kMm) << " mm  max |hdg| "
    << opt("%.3f", st.max_abs_heading_error_rad, kDeg) << " deg  min separation "
    << opt("%.3f", st.min_separation_m) << " m  reference d " << fmt("%.2f", s.reference.distance_m)
    << " m gamma " << fmt("%.1f", s.reference.bearing_rad * kDeg) << " deg\n";
  char row[224];
  std::snprintf(row, sizeof row, "%-20s %9s %9s %8s %10s %6s %8s %8s %8s %8s %5s %8s\n", "topic",
                "received", "accepted", "rejected", "unexpected", "lost", "rate_hz", "age_s",
                "dds_lost", "deadline", "alive", "traffic");
  o << row;
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    const TopicStatus& t = s.topics[i];
    std::snprintf(
        row, sizeof row, "%-20s %9llu %9llu %8llu %10llu %6llu %8.2f %8s %8llu %8llu %5d %8llu\n",
        std::string(topic_key(static_cast<Topic>(i))).c_str(),
        static_cast<unsigned long long>(t.received), static_cast<unsigned long long>(t.accepted),
        static_cast<unsigned long long>(t.rejected),
        static_cast<unsigned long long>(t.unexpected_mmsi), static_cast<unsigned long long>(t.lost),
        t.rate_hz, opt("%.2f", t.age_s).c_str(), static_cast<unsigned long long>(t.dds_lost),
        static_cast<unsigned long long>(t.deadline_missed), t.alive_writers,
        static_cast<unsigned long long>(t.traffic));
    o << row;
  }
  o << "commands  received " << s.commands.received << "  accepted " << s.commands.accepted
    << "  followers " << ids_text(s.commands.followers) << "\n";
  o << "fleet  " << s.fleet_count << " vessels  dropped " << s.fleet_dropped << "  expired "
    << s.fleet_expired << "\n";
  if (s.alarms.empty()) {
    o << "alarms  none\n";
  } else {
    for (const Alarm& a : s.alarms) {
      const bool loud = ansi && a.active && !a.acked;
      o << (loud ? "\x1b[1;31m" : "") << (a.active ? "ALARM " : "cleared ") << a.id << ": "
        << a.detail << (a.acked ? "  (acknowledged)" : "") << (loud ? "\x1b[0m" : "") << "\n";
    }
  }
  return o.str();
}

// ---- JSON pieces (json_parts.h) ----------------------------------------------------------------

namespace json_parts {

json ship(const std::optional<ShipStatus>& ship, bool vessel, std::optional<double> now_t_s) {
  if (!ship) return nullptr;
  json j;
  if (now_t_s) {  // the console's Ship, in docs/console.md's order
    j = {{"mmsi", ship->mmsi},
         {"name", or_null(ship->name)},
         {"north_m", or_null(ship->north_m)},
         {"east_m", or_null(ship->east_m)},
         {"lat_deg", or_null(ship->lat_deg)},
         {"lon_deg", or_null(ship->lon_deg)},
         {"heading_rad", or_null(ship->heading_rad)},
         {"cog_rad", or_null(ship->cog_rad)},
         {"sog_mps", or_null(ship->sog_mps)},
         {"at_t_s", ship->at_t_s},
         {"age_s", *now_t_s - ship->at_t_s}};
  } else {  // the JSON Lines order, new fields last
    j = {{"mmsi", ship->mmsi},
         {"name", or_null(ship->name)},
         {"north_m", or_null(ship->north_m)},
         {"east_m", or_null(ship->east_m)},
         {"heading_rad", or_null(ship->heading_rad)},
         {"sog_mps", or_null(ship->sog_mps)},
         {"at_t_s", ship->at_t_s},
         {"lat_deg", or_null(ship->lat_deg)},
         {"lon_deg", or_null(ship->lon_deg)},
         {"cog_rad", or_null(ship->cog_rad)}};
  }
  if (vessel) j["stale"] = ship->stale.value_or(false);
  return j;
}

json offset(const control::ReferenceOffset& o) {
  return {{"distance_m", o.distance_m},
          {"bearing_rad", o.bearing_rad},
          {"heading_offset_rad", o.heading_offset_rad}};
}

json follower(const FollowerStatus& fs) {
  const ais::CoordinationStatus& f = fs.status;
  return {{"follower_id", f.follower_id},
          {"mode", ais::coordination_mode_name(f.mode)},
          {"scheme", ais::scheme_name(f.scheme)},
          {"feedback", ais::feedback_name(f.feedback)},
          {"along_error_m", f.along_error_m},
          {"across_error_m", f.across_error_m},
          {"heading_error_rad", f.heading_error_rad},
          {"reference", offset({f.reference_distance_m, f.reference_bearing_rad,
                                f.reference_heading_offset_rad})},
          {"report_age_s", f.report_age_s},
          {"report_rate_hz", f.report_rate_hz},
          {"reports_received", f.reports_received},
          {"reports_rejected", f.reports_rejected},
          {"reports_lost", f.reports_lost},
          {"reports_deadline_missed", f.reports_deadline_missed},
          {"reports_dds_lost", f.reports_dds_lost},
          {"leader_alive", f.leader_alive},
          {"own_states_received", f.own_states_received},
          {"own_states_rejected", f.own_states_rejected},
          {"own_states_lost", f.own_states_lost},
          {"own_states_deadline_missed", f.own_states_deadline_missed},
          {"setpoints_applied", f.setpoints_applied},
          {"setpoints_refused", f.setpoints_refused},
          {"setpoints_rejected", f.setpoints_rejected},
          {"commands_sent", f.commands_sent},
          {"commands_deadline_missed", f.commands_deadline_missed},
          {"saturation_fraction", f.saturation_fraction},
          {"age_s", fs.age_s},
          {"broken_away", f.broken_away},
          {"nearest_follower_mmsi", f.nearest_follower_mmsi},
          {"nearest_follower_distance_m", f.nearest_follower_distance_m},
          {"separation_alarm", f.separation_alarm},
          {"pair_failed", f.pair_failed}};
}

json formation(const std::optional<FormationSample>& f) {
  if (!f) return nullptr;
  const FormationError& e = f->error;
  return {{"along_m", e.along_m},
          {"across_m", e.across_m},
          {"heading_rad", e.heading_rad},
          {"position_error_m", e.position_error_m},
          {"separation_m", f->separation_m},
          {"at_t_s", f->at_t_s}};
}

json formation_stats(const FormationStats& st) {
  return {{"since_t_s", st.since_t_s},
          {"samples", st.samples},
          {"skipped", st.skipped},
          {"rms_position_error_m", or_null(st.rms_position_error_m)},
          {"max_position_error_m", or_null(st.max_position_error_m)},
          {"max_abs_heading_error_rad", or_null(st.max_abs_heading_error_rad)},
          {"min_separation_m", or_null(st.min_separation_m)},
          {"min_separation_at_t_s", or_null(st.min_separation_at_t_s)}};
}

json alarm(const Alarm& a) {
  return {{"id", a.id},
          {"kind", alarm_name(a.kind)},
          {"subject", a.subject},
          {"detail", a.detail},
          {"severity", severity_name(a.severity)},
          {"raised_t_s", a.raised_t_s},
          {"active", a.active},
          {"acked", a.acked},
          {"acked_at_t_s", or_null(a.acked_at_t_s)}};
}

json limits(const model::ThrustLimits& l) {
  return {{"surge_n", l.surge_n}, {"sway_n", l.sway_n}, {"yaw_nm", l.yaw_nm}};
}

}  // namespace json_parts

}  // namespace alongside::monitor
