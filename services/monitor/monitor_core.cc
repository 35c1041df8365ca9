#include "services/monitor/monitor_core.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/model/angles.h"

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

void check_finite_at_least(const char* field, double v, double min, bool strict) {
  if (!std::isfinite(v) || (strict ? !(v > min) : !(v >= min))) {
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(v) + ": expected " +
                                (strict ? "> " : ">= ") + std::to_string(min) + ", finite");
  }
}

void check_closed(const char* field, double v, double lo, double hi, const char* range) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(v) + ": expected " +
                                range);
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

std::string_view alarm_name(AlarmKind kind) {
  switch (kind) {
    case AlarmKind::kSecondFollower:
      return "second_follower";
    case AlarmKind::kUnexpectedMmsi:
      return "unexpected_mmsi";
    case AlarmKind::kInvalidSamples:
      return "invalid_samples";
    case AlarmKind::kReportGap:
      return "report_gap";
    case AlarmKind::kCommandsStale:
      return "commands_stale";
    case AlarmKind::kFollowerSafe:
      return "follower_safe";
    case AlarmKind::kSeparationLow:
      return "separation_low";
  }
  return "unknown";
}

std::string_view mode_name(ais::CoordinationMode mode) {
  switch (mode) {
    case ais::CoordinationMode::kWaiting:
      return "waiting";
    case ais::CoordinationMode::kCoordinating:
      return "coordinating";
    case ais::CoordinationMode::kPredicting:
      return "coasting";  // MODE_PREDICTING
    case ais::CoordinationMode::kSafe:
      return "safe";
    case ais::CoordinationMode::kReentering:
      return "rejoining";  // MODE_REENTERING
    case ais::CoordinationMode::kUnspecified:
      break;
  }
  return "unspecified";
}

std::string_view scheme_name(ais::Scheme scheme) {
  switch (scheme) {
    case ais::Scheme::kObserverController:
      return "observer_controller";
    case ais::Scheme::kVirtualVehicle:
      return "virtual_vehicle";
    case ais::Scheme::kUnspecified:
      break;
  }
  return "unspecified";
}

std::string_view feedback_name(ais::Feedback feedback) {
  switch (feedback) {
    case ais::Feedback::kState:
      return "state";
    case ais::Feedback::kOutput:
      return "output";
    case ais::Feedback::kUnspecified:
      break;
  }
  return "unspecified";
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
    : config_(checked(config)), frame_(config.origin), reference_(config.reference) {}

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

void MonitorCore::accept(Topic t, std::uint64_t key, std::uint64_t seq, std::int64_t source_ns,
                         std::int64_t now_ns) {
  TopicState& s = state(t);
  ++s.counts.accepted;
  s.accepted_at_ns.push_back(now_ns);
  if (!s.newest_source_ns || source_ns > *s.newest_source_ns) s.newest_source_ns = source_ns;
  const auto it = s.last_seq.find(key);
  if (it == s.last_seq.end()) {
    s.last_seq.emplace(key, seq);
    return;
  }
  if (seq > it->second + 1) s.counts.lost += seq - it->second - 1;
  if (seq != it->second) it->second = seq;  // larger: newer; smaller: a restarted publisher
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

namespace {
/// A ship's picture from a validated position part; nullopt fields where AIS said n/a.
ShipStatus ship_from(const ais::PositionReport& r, const ais::LocalNedFrame& frame,
                     std::int64_t epoch_unix_ns) {
  ShipStatus ship;
  ship.mmsi = r.mmsi;
  ship.at_t_s = seconds(r.source_time_ns - epoch_unix_ns);
  const ais::Result<ais::PositionFix> fix = ais::decode(r);
  if (!fix) return ship;  // validated before: not expected
  const ais::PositionFix& f = fix.value();
  if (f.position) {
    const Eigen::Vector2d p = frame.to_ned_2d(*f.position);
    ship.north_m = p.x();
    ship.east_m = p.y();
    if (f.heading_rad) {
      ship.heading_rad = ais::wrap_rad_2pi(frame.heading_in_frame(*f.position, *f.heading_rad));
    }
  } else if (f.heading_rad) {
    ship.heading_rad = *f.heading_rad;
  }
  ship.sog_mps = f.sog_mps;
  return ship;
}

std::string error_text(const ais::Validation& v) { return v.ok() ? "" : v.error().message(); }
}  // namespace

std::vector<LogEvent> MonitorCore::on_sample(const ais::PositionReport& report,
                                             std::int64_t now_ns) {
  std::vector<LogEvent> events;
  const ais::Validation v = ais::validate(report);
  if (!gate_valid(Topic::kPositionReport, v.ok(), report.mmsi, report.sequence_number,
                  error_text(v), now_ns, events)) {
    return events;
  }
  if (report.mmsi != config_.leader_mmsi && report.mmsi != config_.vessel_mmsi) {
    unexpected(Topic::kPositionReport, report.mmsi, "mmsi", now_ns, events);
    return events;
  }
  accept(Topic::kPositionReport, report.mmsi, report.sequence_number, report.source_time_ns,
         now_ns);
  if (report.mmsi != config_.leader_mmsi) return events;  // the vessel's own AIS: counted only
  if (leader_ && report.source_time_ns < leader_report_ns_.value_or(0)) return events;
  leader_report_ns_ = report.source_time_ns;
  ShipStatus ship = ship_from(report, frame_, config_.epoch_unix_ns);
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
  if (data.mmsi != config_.leader_mmsi && data.mmsi != config_.vessel_mmsi) {
    unexpected(Topic::kStaticVoyageData, data.mmsi, "mmsi", now_ns, events);
    return events;
  }
  accept(Topic::kStaticVoyageData, data.mmsi, data.sequence_number, data.source_time_ns, now_ns);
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
  accept(Topic::kOwnShipState, p.mmsi, p.sequence_number, p.source_time_ns, now_ns);
  ShipStatus ship = ship_from(p, frame_, config_.epoch_unix_ns);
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
  accept(Topic::kThrustCommand, command.follower_id, command.sequence_number,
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
  accept(Topic::kCoordinationStatus, status.follower_id, status.sequence_number,
         status.source_time_ns, now_ns);
  follower_heard(status.follower_id, now_ns, "coordination_status", events);
  if (!follower_ || status.source_time_ns >= follower_->status.source_time_ns) {
    follower_ = FollowerStatus{status, 0.0};
    reference_ = control::ReferenceOffset{status.reference_distance_m, status.reference_bearing_rad,
                                          status.reference_heading_offset_rad};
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
  accept(Topic::kStationSetpoint, setpoint.vessel_mmsi, setpoint.sequence_number,
         setpoint.source_time_ns, now_ns);
  return events;
}

Snapshot MonitorCore::snapshot(std::int64_t now_ns) const {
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
  }
  s.reference = reference_;

  // ---- alarms, in AlarmKind order ----
  if (const auto present = heard_since(followers_heard_ns_, presence_ns); present.size() >= 2) {
    s.alarms.push_back(
        {AlarmKind::kSecondFollower, "follower_ids=" + ids_text(present) +
                                         " vessel_mmsi=" + std::to_string(config_.vessel_mmsi)});
  }
  if (const auto present = heard_since(unexpected_heard_ns_, presence_ns); !present.empty()) {
    s.alarms.push_back({AlarmKind::kUnexpectedMmsi, "mmsis=" + ids_text(present)});
  }
  if (!invalid_detail.empty()) s.alarms.push_back({AlarmKind::kInvalidSamples, invalid_detail});
  if (leader_report_ns_) {
    const double age_s = seconds(now_ns - *leader_report_ns_);
    if (age_s > config_.stale_after_s) {
      char text[96];
      std::snprintf(text, sizeof text, "leader report_age_s=%.3f > %.3f", age_s,
                    config_.stale_after_s);
      s.alarms.push_back({AlarmKind::kReportGap, text});
    }
  } else if (seconds(now_ns - config_.start_unix_ns) > config_.stale_after_s) {
    s.alarms.push_back({AlarmKind::kReportGap, "no leader report yet"});
  }
  if (vessel_ && vessel_->stale.value_or(false)) {
    s.alarms.push_back(
        {AlarmKind::kCommandsStale, "vessel navigation_status=2 (not under command)"});
  }
  if (follower_ && follower_->status.mode == ais::CoordinationMode::kSafe) {
    char text[96];
    std::snprintf(text, sizeof text, "follower_id=%u report_age_s=%.3f",
                  follower_->status.follower_id, follower_->status.report_age_s);
    s.alarms.push_back({AlarmKind::kFollowerSafe, text});
  }
  if (config_.min_separation_m > 0.0 && formation_ &&
      formation_->separation_m < config_.min_separation_m) {
    char text[128];
    std::snprintf(text, sizeof text, "separation_m=%.3f < %.3f at_t_s=%.3f",
                  formation_->separation_m, config_.min_separation_m, formation_->at_t_s);
    s.alarms.push_back({AlarmKind::kSeparationLow, text});
  }
  return s;
}

std::vector<LogEvent> AlarmLog::update(const std::vector<Alarm>& active) {
  std::vector<LogEvent> events;
  std::set<AlarmKind> now;
  for (const Alarm& a : active) {
    now.insert(a.kind);
    if (!active_.contains(a.kind)) {
      events.push_back({Severity::kWarn, "alarm raised kind=" + std::string(alarm_name(a.kind)) +
                                             " detail=\"" + a.detail + "\""});
    }
  }
  for (const AlarmKind k : active_) {
    if (!now.contains(k)) {
      events.push_back({Severity::kInfo, "alarm cleared kind=" + std::string(alarm_name(k))});
    }
  }
  active_ = std::move(now);
  return events;
}

// ---- renderings ---------------------------------------------------------------------------

namespace {
using json = nlohmann::ordered_json;

template <typename T>
json or_null(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

json ship_json(const std::optional<ShipStatus>& ship, bool vessel) {
  if (!ship) return nullptr;
  json j = {{"mmsi", ship->mmsi},
            {"name", or_null(ship->name)},
            {"north_m", or_null(ship->north_m)},
            {"east_m", or_null(ship->east_m)},
            {"heading_rad", or_null(ship->heading_rad)},
            {"sog_mps", or_null(ship->sog_mps)},
            {"at_t_s", ship->at_t_s}};
  if (vessel) j["stale"] = ship->stale.value_or(false);
  return j;
}

json offset_json(const control::ReferenceOffset& o) {
  return {{"distance_m", o.distance_m},
          {"bearing_rad", o.bearing_rad},
          {"heading_offset_rad", o.heading_offset_rad}};
}
}  // namespace

std::string to_json_line(const Snapshot& s, LineType type) {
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
                                                             {"alive_writers", t.alive_writers}};
  }
  j["topics"] = std::move(topics);
  j["rejected_total"] = s.rejected_total;
  j["leader"] = ship_json(s.leader, false);
  j["vessel"] = ship_json(s.vessel, true);
  if (s.follower) {
    const ais::CoordinationStatus& f = s.follower->status;
    j["follower"] = {{"follower_id", f.follower_id},
                     {"mode", mode_name(f.mode)},
                     {"scheme", scheme_name(f.scheme)},
                     {"feedback", feedback_name(f.feedback)},
                     {"along_error_m", f.along_error_m},
                     {"across_error_m", f.across_error_m},
                     {"heading_error_rad", f.heading_error_rad},
                     {"reference", offset_json({f.reference_distance_m, f.reference_bearing_rad,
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
                     {"age_s", s.follower->age_s}};
  } else {
    j["follower"] = nullptr;
  }
  if (s.formation) {
    const FormationError& e = s.formation->error;
    j["formation"] = {{"along_m", e.along_m},
                      {"across_m", e.across_m},
                      {"heading_rad", e.heading_rad},
                      {"position_error_m", e.position_error_m},
                      {"separation_m", s.formation->separation_m},
                      {"at_t_s", s.formation->at_t_s}};
  } else {
    j["formation"] = nullptr;
  }
  const FormationStats& st = s.formation_stats;
  j["formation_stats"] = {{"since_t_s", st.since_t_s},
                          {"samples", st.samples},
                          {"skipped", st.skipped},
                          {"rms_position_error_m", or_null(st.rms_position_error_m)},
                          {"max_position_error_m", or_null(st.max_position_error_m)},
                          {"max_abs_heading_error_rad", or_null(st.max_abs_heading_error_rad)},
                          {"min_separation_m", or_null(st.min_separation_m)},
                          {"min_separation_at_t_s", or_null(st.min_separation_at_t_s)}};
  j["reference"] = offset_json(s.reference);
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
  json alarms = json::array();
  for (const Alarm& a : s.alarms)
    alarms.push_back({{"kind", alarm_name(a.kind)}, {"detail", a.detail}});
  j["alarms"] = std::move(alarms);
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
  std::ostringstream o;
  o << "alongside-monitor  t " << fmt("%.2f", s.t_s) << " s  rejected_total " << s.rejected_total
    << "  alarms " << s.alarms.size() << "\n";
  o << ship_line("leader  ", s.leader);
  o << ship_line("vessel  ", s.vessel);
  if (s.follower) {
    const ais::CoordinationStatus& f = s.follower->status;
    o << "follower  " << f.follower_id << " " << mode_name(f.mode) << " " << scheme_name(f.scheme)
      << "/" << feedback_name(f.feedback) << "  along " << fmt("%.1f", f.along_error_m * kMm)
      << " mm  across " << fmt("%.1f", f.across_error_m * kMm) << " mm  hdg "
      << fmt("%.3f", f.heading_error_rad * kDeg) << " deg  report age "
      << fmt("%.2f", f.report_age_s) << " s  reports " << f.reports_received << "/"
      << f.reports_rejected << "/" << f.reports_lost << " (recv/rej/lost)  deadline missed "
      << f.reports_deadline_missed << "  leader " << (f.leader_alive ? "alive" : "NOT ALIVE")
      << "  commands " << f.commands_sent << "  sat " << fmt("%.0f", f.saturation_fraction * 100.0)
      << " %\n";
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
  std::snprintf(row, sizeof row, "%-20s %9s %9s %8s %10s %6s %8s %8s %8s %8s %5s\n", "topic",
                "received", "accepted", "rejected", "unexpected", "lost", "rate_hz", "age_s",
                "dds_lost", "deadline", "alive");
  o << row;
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    const TopicStatus& t = s.topics[i];
    std::snprintf(
        row, sizeof row, "%-20s %9llu %9llu %8llu %10llu %6llu %8.2f %8s %8llu %8llu %5d\n",
        std::string(topic_key(static_cast<Topic>(i))).c_str(),
        static_cast<unsigned long long>(t.received), static_cast<unsigned long long>(t.accepted),
        static_cast<unsigned long long>(t.rejected),
        static_cast<unsigned long long>(t.unexpected_mmsi), static_cast<unsigned long long>(t.lost),
        t.rate_hz, opt("%.2f", t.age_s).c_str(), static_cast<unsigned long long>(t.dds_lost),
        static_cast<unsigned long long>(t.deadline_missed), t.alive_writers);
    o << row;
  }
  o << "commands  received " << s.commands.received << "  accepted " << s.commands.accepted
    << "  followers " << ids_text(s.commands.followers) << "\n";
  if (s.alarms.empty()) {
    o << "alarms  none\n";
  } else {
    for (const Alarm& a : s.alarms) {
      o << (ansi ? "\x1b[1;31m" : "") << "ALARM " << alarm_name(a.kind) << ": " << a.detail
        << (ansi ? "\x1b[0m" : "") << "\n";
    }
  }
  return o.str();
}

}  // namespace alongside::monitor
