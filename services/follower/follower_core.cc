#include "services/follower/follower_core.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/control/dead_reckoning.h"
#include "common/model/angles.h"
#include "common/model/rotation.h"

namespace alongside::follower {

namespace {

control::PoseSample sample_of(const LeaderFix& f) {
  return {f.source_time_ns, f.eta_n, f.ground_velocity_n, f.rate_of_turn_radps, std::nullopt};
}
std::optional<control::PoseSample> sample_of(const std::optional<LeaderFix>& f) {
  return f ? std::optional<control::PoseSample>(sample_of(*f)) : std::nullopt;
}
control::PoseSample sample_of(const OwnFix& f) {
  return {f.source_time_ns, f.eta_n, std::nullopt, std::nullopt, f.eta_dot_n};
}
std::optional<control::PoseSample> sample_of(const std::optional<OwnFix>& f) {
  return f ? std::optional<control::PoseSample>(sample_of(*f)) : std::nullopt;
}

}  // namespace

std::string_view reject_name(Reject reason) {
  switch (reason) {
    case Reject::kInvalid:
      return "invalid";
    case Reject::kNoPosition:
      return "no_position";
    case Reject::kNoHeading:
      return "no_heading";
    case Reject::kUnexpectedMmsi:
      return "unexpected_mmsi";
    case Reject::kOwnVessel:
      return "own_vessel";
    case Reject::kDuplicate:
      return "duplicate";
    case Reject::kOutOfOrder:
      return "out_of_order";
    case Reject::kFuture:
      return "future";
    case Reject::kOutlier:
      return "outlier";
    case Reject::kOtherVessel:
      return "other_vessel";
    case Reject::kTraffic:
      return "traffic";
    case Reject::kTooOld:
      return "too_old";
  }
  return "unknown";
}

std::uint64_t StreamCounts::errors() const {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < kRejectCount; ++i) {
    const auto r = static_cast<Reject>(i);
    if (r != Reject::kOwnVessel && r != Reject::kOtherVessel && r != Reject::kTraffic) {
      n += rejected[i];
    }
  }
  return n;
}

template <typename T>
Verdict<T> SampleGate::reject(StreamCounts& counts, Reject r, std::string detail) {
  ++counts.rejected[static_cast<std::size_t>(r)];
  Verdict<T> v;
  v.reason = r;
  v.detail = std::move(detail);
  return v;
}

std::optional<Reject> SampleGate::check_order(const std::optional<Newest>& newest,
                                              std::uint64_t seq, std::int64_t time_ns) const {
  if (!newest) return std::nullopt;
  if (seq == newest->sequence_number) return Reject::kDuplicate;
  if (seq < newest->sequence_number || time_ns < newest->source_time_ns) {
    return Reject::kOutOfOrder;
  }
  return std::nullopt;
}

namespace {

/// kTooOld's detail when time_ns is more than max_age_s before now (none: not checked / fresh).
std::optional<std::string> too_old(std::int64_t time_ns, std::optional<std::int64_t> now_unix_ns,
                                   double max_age_s) {
  if (!now_unix_ns) return std::nullopt;
  const double age_s = static_cast<double>(*now_unix_ns - time_ns) / 1e9;
  if (!(age_s > max_age_s)) return std::nullopt;
  return "source_time_ns " + std::to_string(time_ns) + " is " + std::to_string(age_s) +
         " s old (max_age_s " + std::to_string(max_age_s) + ")";
}

/// The pose of a decoded fix in the frame, or why there is none.
std::optional<Reject> pose_of(const ais::PositionFix& fix, const ais::LocalNedFrame& frame,
                              Eigen::Vector3d& eta_n) {
  if (!fix.position) return Reject::kNoPosition;
  if (!fix.heading_rad) return Reject::kNoHeading;
  const Eigen::Vector2d p = frame.to_ned_2d(*fix.position);
  eta_n = Eigen::Vector3d(
      p.x(), p.y(), ais::wrap_rad_2pi(frame.heading_in_frame(*fix.position, *fix.heading_rad)));
  return std::nullopt;
}

}  // namespace

bool SampleGate::plausible(const LeaderFix& from, const LeaderFix& fix) const {
  const double dt_s = static_cast<double>(fix.source_time_ns - from.source_time_ns) * 1e-9;
  if (!(dt_s > 0.0)) return true;  // order is judged elsewhere
  const Eigen::Vector2d moved = fix.eta_n.head<2>() - from.eta_n.head<2>();
  if (moved.norm() > limits_.leader_max_speed_mps * dt_s + limits_.position_tolerance_m) {
    return false;
  }
  const Eigen::Vector3d predicted = leader_pose_at(from, std::nullopt, fix.source_time_ns);
  const double off_m = (fix.eta_n.head<2>() - predicted.head<2>()).norm();
  return off_m <= 0.5 * limits_.leader_max_accel_mps2 * dt_s * dt_s + limits_.position_tolerance_m;
}

Verdict<LeaderFix> SampleGate::accept(const ais::PositionReport& report,
                                      std::optional<std::int64_t> now_unix_ns) {
  if (report.mmsi != ids_.leader_mmsi && limits_.leader_partition_bound) {
    return reject<LeaderFix>(leader_, Reject::kUnexpectedMmsi,
                             "mmsi " + std::to_string(report.mmsi) +
                                 " in the leader's partition (leader_mmsi " +
                                 std::to_string(ids_.leader_mmsi) + ")");
  }
  if (report.mmsi == ids_.vessel_mmsi) return reject<LeaderFix>(leader_, Reject::kOwnVessel);
  if (report.mmsi != ids_.leader_mmsi) return reject<LeaderFix>(leader_, Reject::kTraffic);
  const ais::Result<ais::PositionFix> fix = ais::decode(report);
  if (!fix) return reject<LeaderFix>(leader_, Reject::kInvalid, fix.error().message());
  LeaderFix out;
  if (const auto r = pose_of(fix.value(), frame_, out.eta_n)) return reject<LeaderFix>(leader_, *r);
  const ais::PositionFix& f = fix.value();
  if (f.sog_mps && f.cog_rad) {
    const double chi = frame_.heading_in_frame(*f.position, *f.cog_rad);
    out.ground_velocity_n = *f.sog_mps * Eigen::Vector2d(std::cos(chi), std::sin(chi));
  } else if (f.sog_mps && *f.sog_mps == 0.0) {
    out.ground_velocity_n = Eigen::Vector2d::Zero();
  }
  if (f.rate_of_turn_radps &&
      std::abs(ais::radps_to_deg_per_min(*f.rate_of_turn_radps)) < ais::kRotMaxDegPerMin) {
    out.rate_of_turn_radps = f.rate_of_turn_radps;
  }
  if (auto old = too_old(report.source_time_ns, now_unix_ns, limits_.max_age_s)) {
    return reject<LeaderFix>(leader_, Reject::kTooOld, std::move(*old));
  }
  if (const auto r = check_order(newest_leader_, report.sequence_number, report.source_time_ns)) {
    return reject<LeaderFix>(leader_, *r);
  }
  if (now_unix_ns && static_cast<double>(report.source_time_ns - *now_unix_ns) >
                         limits_.future_tolerance_s * 1e9) {
    return reject<LeaderFix>(
        leader_, Reject::kFuture,
        "source_time_ns " + std::to_string(report.source_time_ns) + " is " +
            std::to_string(static_cast<double>(report.source_time_ns - *now_unix_ns) * 1e-9) +
            " s ahead of now");
  }
  out.sequence_number = report.sequence_number;
  out.source_time_ns = report.source_time_ns;
  if (last_leader_ && !plausible(*last_leader_, out)) {
    const bool consistent = last_outlier_ && plausible(*last_outlier_, out);
    outlier_run_ = consistent ? outlier_run_ + 1 : 1;
    last_outlier_ = out;
    if (outlier_run_ < limits_.reanchor_after) {
      const Eigen::Vector3d predicted =
          leader_pose_at(*last_leader_, std::nullopt, out.source_time_ns);
      return reject<LeaderFix>(
          leader_, Reject::kOutlier,
          "position " + std::to_string((out.eta_n.head<2>() - predicted.head<2>()).norm()) +
              " m off the track the leader's bounds allow");
    }
  }
  outlier_run_ = 0;
  last_outlier_.reset();
  last_leader_ = out;
  if (newest_leader_) leader_.lost += report.sequence_number - newest_leader_->sequence_number - 1;
  newest_leader_ = Newest{report.sequence_number, report.source_time_ns};
  ++leader_.accepted;
  out.sequence_number = report.sequence_number;
  out.source_time_ns = report.source_time_ns;
  Verdict<LeaderFix> v;
  v.value = out;
  return v;
}

Verdict<OwnFix> SampleGate::accept(const ais::OwnShipState& state,
                                   std::optional<std::int64_t> now_unix_ns) {
  const ais::Result<ais::OwnShipFix> fix = ais::decode(state);
  if (!fix) return reject<OwnFix>(own_, Reject::kInvalid, fix.error().message());
  const ais::PositionReport& p = state.position;
  if (p.mmsi != ids_.vessel_mmsi) {
    return reject<OwnFix>(own_, Reject::kUnexpectedMmsi, "mmsi " + std::to_string(p.mmsi));
  }
  OwnFix out;
  if (const auto r = pose_of(fix.value().position, frame_, out.eta_n)) {
    return reject<OwnFix>(own_, *r);
  }
  if (auto old = too_old(p.source_time_ns, now_unix_ns, limits_.max_age_s)) {
    return reject<OwnFix>(own_, Reject::kTooOld, std::move(*old));
  }
  if (const auto r = check_order(newest_own_, p.sequence_number, p.source_time_ns)) {
    return reject<OwnFix>(own_, *r);
  }
  if (now_unix_ns &&
      static_cast<double>(p.source_time_ns - *now_unix_ns) > limits_.future_tolerance_s * 1e9) {
    return reject<OwnFix>(
        own_, Reject::kFuture,
        "source_time_ns " + std::to_string(p.source_time_ns) + " is " +
            std::to_string(static_cast<double>(p.source_time_ns - *now_unix_ns) * 1e-9) +
            " s ahead of now");
  }
  if (newest_own_) own_.lost += p.sequence_number - newest_own_->sequence_number - 1;
  newest_own_ = Newest{p.sequence_number, p.source_time_ns};
  ++own_.accepted;
  out.sequence_number = p.sequence_number;
  out.source_time_ns = p.source_time_ns;
  if (fix.value().velocity_uv_b_mps && fix.value().yaw_rate_radps) {
    const Eigen::Vector3d nu_b(fix.value().velocity_uv_b_mps->x(),
                               fix.value().velocity_uv_b_mps->y(), *fix.value().yaw_rate_radps);
    out.eta_dot_n = model::rotation_nb(out.eta_n.z()) * nu_b;
  }
  Verdict<OwnFix> v;
  v.value = out;
  return v;
}

Verdict<control::ReferenceOffset> SetpointGate::accept(const ais::StationSetpoint& setpoint,
                                                       std::optional<std::int64_t> now_unix_ns) {
  auto reject = [this](Reject r, std::string detail = {}) {
    ++counts_.rejected[static_cast<std::size_t>(r)];
    Verdict<control::ReferenceOffset> v;
    v.reason = r;
    v.detail = std::move(detail);
    return v;
  };
  if (const ais::Validation valid = ais::validate(setpoint); !valid) {
    return reject(Reject::kInvalid, valid.error().message());
  }
  if (setpoint.vessel_mmsi != ids_.vessel_mmsi) return reject(Reject::kOtherVessel);
  if (setpoint.leader_mmsi != ids_.leader_mmsi) {
    return reject(Reject::kUnexpectedMmsi, "leader_mmsi " + std::to_string(setpoint.leader_mmsi));
  }
  if (auto old = too_old(setpoint.source_time_ns, now_unix_ns, limits_.max_age_s)) {
    return reject(Reject::kTooOld, std::move(*old));
  }
  if (newest_seq_) {
    if (setpoint.sequence_number == *newest_seq_) return reject(Reject::kDuplicate);
    if (setpoint.sequence_number < *newest_seq_) return reject(Reject::kOutOfOrder);
    counts_.lost += setpoint.sequence_number - *newest_seq_ - 1;
  }
  newest_seq_ = setpoint.sequence_number;
  ++counts_.accepted;
  Verdict<control::ReferenceOffset> v;
  v.value = control::ReferenceOffset{setpoint.distance_m, setpoint.bearing_rad,
                                     setpoint.heading_offset_rad};
  return v;
}

std::string_view waiting_name(Waiting w) {
  switch (w) {
    case Waiting::kNone:
      return "none";
    case Waiting::kLeader:
      return "leader";
    case Waiting::kOwnState:
      return "own_state";
    case Waiting::kVelocity:
      return "velocity";
  }
  return "unknown";
}

Assembly assemble(double t_s, const std::optional<LeaderFix>& leader_fresh, bool leader_seen,
                  const std::optional<OwnFix>& own, sim::Feedback feedback) {
  Assembly a;
  if (!leader_seen && !leader_fresh) {
    a.waiting = Waiting::kLeader;
    return a;
  }
  if (!own) {
    a.waiting = Waiting::kOwnState;
    return a;
  }
  if (feedback == sim::Feedback::kState && !own->eta_dot_n) {
    a.waiting = Waiting::kVelocity;
    return a;
  }
  control::CoordinationMeasurements m;
  m.t_s = t_s;
  if (leader_fresh) m.leader_eta_n = leader_fresh->eta_n;
  m.follower_eta_n = own->eta_n;
  if (feedback == sim::Feedback::kState) m.follower_eta_dot_n = own->eta_dot_n;
  a.measurements = m;
  return a;
}

std::string_view between_samples_name(BetweenSamples b) {
  return b == BetweenSamples::kHold ? "hold" : "extrapolate";
}

Eigen::Vector3d own_pose_at(const OwnFix& newest, const std::optional<OwnFix>& previous,
                            std::int64_t time_ns) {
  return control::own_pose_at(sample_of(newest), sample_of(previous), time_ns);
}

void between_samples(control::CoordinationMeasurements& m, BetweenSamples mode,
                     std::int64_t now_unix_ns, const std::optional<LeaderFix>& newest,
                     const std::optional<LeaderFix>& previous, const OwnFix& own,
                     const std::optional<OwnFix>& previous_own, double dead_reckon_horizon_s) {
  if (mode == BetweenSamples::kHold) return;
  m.follower_eta_n = own_pose_at(own, previous_own, now_unix_ns);
  if (!newest) return;
  if (const std::optional<Eigen::Vector3d> pose = control::extrapolated_leader_pose(
          sample_of(*newest), sample_of(previous), now_unix_ns, dead_reckon_horizon_s)) {
    m.leader_eta_n = *pose;
  }
}

void hold_last_course(control::CoordinationMeasurements& m, std::int64_t now_unix_ns,
                      const std::optional<LeaderFix>& newest,
                      const std::optional<LeaderFix>& previous, double dead_reckon_horizon_s) {
  if (m.leader_eta_n || !newest) return;
  m.leader_eta_n = control::leader_pose_on_last_course(sample_of(*newest), sample_of(previous),
                                                       now_unix_ns, dead_reckon_horizon_s);
}

void add_reported_rates(control::CoordinationMeasurements& m,
                        const std::optional<LeaderFix>& newest, const OwnFix& own) {
  if (newest && newest->ground_velocity_n) {
    m.reported.leader_eta_dot_n =
        Eigen::Vector3d(newest->ground_velocity_n->x(), newest->ground_velocity_n->y(),
                        newest->rate_of_turn_radps.value_or(0.0));
  }
  m.reported.follower_eta_dot_n = own.eta_dot_n;
}

LeaderFrameError leader_frame_error(const Eigen::Vector3d& e_n, double leader_heading_rad) {
  const double c = std::cos(leader_heading_rad), s = std::sin(leader_heading_rad);
  LeaderFrameError e;
  e.along_m = c * e_n.x() + s * e_n.y();
  e.across_m = -s * e_n.x() + c * e_n.y();
  e.heading_rad = model::wrap_to_pi(e_n.z());
  return e;
}

Eigen::Vector3d leader_body_velocity(const Eigen::Vector3d& x_dot_r_hat_n,
                                     double leader_heading_rad,
                                     const control::ReferenceOffset& offset) {
  const double r = x_dot_r_hat_n.z();
  const Eigen::Vector3d d_b = offset.offset_b();
  const Eigen::Matrix3d rot = model::rotation_nb(leader_heading_rad);
  const Eigen::Vector3d s_d(-r * d_b.y(), r * d_b.x(), 0.0);  // S(r) d_r
  const Eigen::Vector3d x_dot_m_n = x_dot_r_hat_n - rot * s_d;
  return rot.transpose() * x_dot_m_n;
}

std::int64_t command_valid_for_ns(std::int64_t control_period_ns, double min_valid_wall_s,
                                  double time_scale) {
  const std::int64_t by_periods = kCommandValidPeriods * control_period_ns;
  const auto by_wall = static_cast<std::int64_t>(std::llround(min_valid_wall_s * time_scale * 1e9));
  return std::max(by_periods, by_wall);
}

ais::ThrustCommand make_command(const Identity& ids, std::uint32_t follower_id,
                                std::uint64_t sequence_number, std::int64_t source_time_ns,
                                std::int64_t valid_for_ns, std::int64_t leader_report_time_ns,
                                const Eigen::Vector3d& tau_b) {
  ais::ThrustCommand c;
  c.vessel_mmsi = ids.vessel_mmsi;
  c.follower_id = follower_id;
  c.sequence_number = sequence_number;
  c.source_time_ns = source_time_ns;
  c.valid_for_ns = valid_for_ns;
  c.leader_report_time_ns = leader_report_time_ns;
  c.force_x_n = tau_b.x();
  c.force_y_n = tau_b.y();
  c.moment_z_nm = tau_b.z();
  return c;
}

Eigen::Vector3d leader_pose_at(const LeaderFix& newest, const std::optional<LeaderFix>& previous,
                               std::int64_t time_ns) {
  return control::leader_pose_at(sample_of(newest), sample_of(previous), time_ns);
}

ais::CoordinationMode mode_for(bool have_command, double report_age_s) {
  if (!have_command) return ais::CoordinationMode::kWaiting;
  if (report_age_s <= kPredictAfterS) return ais::CoordinationMode::kCoordinating;
  if (report_age_s <= kSafeAfterS) return ais::CoordinationMode::kPredicting;
  return ais::CoordinationMode::kSafe;
}

std::string_view mode_name(ais::CoordinationMode m) { return ais::coordination_mode_name(m); }

std::string_view safe_policy_name(SafePolicy p) {
  switch (p) {
    case SafePolicy::kHold:
      return "hold";
    case SafePolicy::kSlowDown:
      return "slow_down";
    case SafePolicy::kBreakAway:
      return "break_away";
  }
  return "unknown";
}

void validate(const ModeConfig& c) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument(what);
  };
  require(std::isfinite(c.coast_after_s) && c.coast_after_s > 0.0,
          "coast_after_s must be finite and > 0");
  require(std::isfinite(c.safe_after_s) && c.safe_after_s > c.coast_after_s,
          "safe_after_s must be finite and > coast_after_s");
  require(std::isfinite(c.slow_down_s) && c.slow_down_s > 0.0, "slow_down_s must be > 0");
  require(std::isfinite(c.break_away_distance_m) && c.break_away_distance_m >= 0.0,
          "break_away_distance_m must be finite and >= 0");
  require(std::isfinite(c.rejoin_ramp_s) && c.rejoin_ramp_s > 0.0, "rejoin_ramp_s must be > 0");
  require(std::isfinite(c.rejoin_error_m) && c.rejoin_error_m > 0.0, "rejoin_error_m must be > 0");
  require(std::isfinite(c.rejoin_hold_s) && c.rejoin_hold_s >= 0.0, "rejoin_hold_s must be >= 0");
}

ModeMachine::ModeMachine(ModeConfig config) : config_(config) { validate(config_); }

ModeChange ModeMachine::enter(ais::CoordinationMode to, double t_s, std::string reason) {
  ModeChange c{mode_, to, std::move(reason)};
  mode_ = to;
  since_s_ = t_s;
  settled_since_s_.reset();
  return c;
}

std::optional<ModeChange> ModeMachine::step(double t_s, bool inputs_complete,
                                            std::optional<double> report_age_s,
                                            std::optional<double> position_error_m,
                                            const LinkEvents& events) {
  using M = ais::CoordinationMode;
  const double age = report_age_s.value_or(0.0);
  auto age_text = [&] { return "report_age_s=" + std::to_string(age); };
  // QoS events (a wall-time deadline missed while the report is overdue in scenario time, or
  // the writer's liveliness lost): at least COASTING while they last.
  const bool deadline =
      events.deadline_missed && (events.report_interval_s <= 0.0 ||
                                 age > kDeadlineOverdueIntervals * events.report_interval_s);
  const bool link_event = report_age_s && (events.liveliness_lost || deadline);
  auto event_text = [&] {
    return std::string(events.liveliness_lost ? "liveliness_lost " : "deadline_missed ") +
           age_text();
  };
  const bool fresh = report_age_s && age <= config_.coast_after_s && !link_event;
  switch (mode_) {
    case M::kUnspecified:
    case M::kWaiting:
      if (inputs_complete && join_late_) {
        return enter(M::kReentering, t_s, "inputs complete, joined a running fleet");
      }
      if (inputs_complete) return enter(M::kCoordinating, t_s, "inputs complete");
      return std::nullopt;
    case M::kCoordinating:
      if (age > config_.safe_after_s) return enter(M::kSafe, t_s, age_text());
      if (age > config_.coast_after_s) return enter(M::kPredicting, t_s, age_text());
      if (link_event) return enter(M::kPredicting, t_s, event_text());
      return std::nullopt;
    case M::kPredicting:  // COASTING
      if (age > config_.safe_after_s) return enter(M::kSafe, t_s, age_text());
      if (fresh) return enter(M::kCoordinating, t_s, "reports fresh again, " + age_text());
      return std::nullopt;
    case M::kSafe:
      if (fresh) return enter(M::kReentering, t_s, "reports fresh again, " + age_text());
      return std::nullopt;
    case M::kReentering:  // REJOINING
      if (age > config_.safe_after_s) return enter(M::kSafe, t_s, age_text());
      if (age > config_.coast_after_s) return enter(M::kPredicting, t_s, age_text());
      if (link_event) return enter(M::kPredicting, t_s, event_text());
      if (position_error_m && *position_error_m < config_.rejoin_error_m) {
        if (!settled_since_s_) settled_since_s_ = t_s;
        if (t_s - *settled_since_s_ >= config_.rejoin_hold_s &&
            t_s - since_s_ >= config_.rejoin_ramp_s) {
          return enter(M::kCoordinating, t_s,
                       "rejoined: |e| under " + std::to_string(config_.rejoin_error_m) + " m for " +
                           std::to_string(config_.rejoin_hold_s) + " s");
        }
      } else {
        settled_since_s_.reset();
      }
      return std::nullopt;
  }
  return std::nullopt;
}

double ModeMachine::thrust_scale(double t_s) const {
  if (mode_ != ais::CoordinationMode::kSafe || config_.safe_policy != SafePolicy::kSlowDown) {
    return 1.0;
  }
  return std::clamp(1.0 - (t_s - since_s_) / config_.slow_down_s, 0.0, 1.0);
}

bool ModeMachine::commanding(double t_s) const {
  if (mode_ == ais::CoordinationMode::kWaiting || mode_ == ais::CoordinationMode::kUnspecified) {
    return false;
  }
  return thrust_scale(t_s) > 0.0;
}

double ModeMachine::rejoin_weight(double t_s) const {
  if (mode_ != ais::CoordinationMode::kReentering) return 1.0;
  return std::clamp((t_s - since_s_) / config_.rejoin_ramp_s, 0.0, 1.0);
}

std::optional<LeaderFrameError> measured_error(const std::optional<LeaderFix>& newest_leader,
                                               const std::optional<LeaderFix>& previous_leader,
                                               const std::optional<OwnFix>& own,
                                               const control::ReferenceOffset& offset) {
  if (!newest_leader || !own) return std::nullopt;
  const Eigen::Vector3d x_m = leader_pose_at(*newest_leader, previous_leader, own->source_time_ns);
  const Eigen::Vector3d x_r = control::reference_pose(x_m, offset);
  return leader_frame_error(own->eta_n - x_r, x_m.z());
}

void LinkTracker::on_report(std::int64_t source_time_ns) {
  report_times_.push_back(source_time_ns);
  if (report_times_.size() > kWindow) report_times_.pop_front();
}

double LinkTracker::report_rate_hz() const {
  if (report_times_.size() < 2) return 0.0;
  const double span_s = static_cast<double>(report_times_.back() - report_times_.front()) * 1e-9;
  if (!(span_s > 0.0)) return 0.0;
  return static_cast<double>(report_times_.size() - 1) / span_s;
}

void LinkTracker::on_step(bool saturated) {
  saturated_.push_back(saturated);
  if (saturated) ++saturated_count_;
  if (saturated_.size() > kWindow) {
    if (saturated_.front()) --saturated_count_;
    saturated_.pop_front();
  }
}

double LinkTracker::saturation_fraction() const {
  if (saturated_.empty()) return 0.0;
  return static_cast<double>(saturated_count_) / static_cast<double>(saturated_.size());
}

std::array<bool, 3> saturation(const Eigen::Vector3d& tau_b,
                               const std::optional<model::ThrustLimits>& limits) {
  if (!limits) return {false, false, false};
  return {std::abs(tau_b.x()) > limits->surge_n, std::abs(tau_b.y()) > limits->sway_n,
          std::abs(tau_b.z()) > limits->yaw_nm};
}

ais::Scheme to_ais(sim::Scheme s) {
  return s == sim::Scheme::kObserverController ? ais::Scheme::kObserverController
                                               : ais::Scheme::kVirtualVehicle;
}

ais::Feedback to_ais(sim::Feedback f) {
  return f == sim::Feedback::kState ? ais::Feedback::kState : ais::Feedback::kOutput;
}

std::string_view scheme_name(sim::Scheme s) {
  return s == sim::Scheme::kObserverController ? "observer_controller" : "virtual_vehicle";
}

Eigen::Vector3d leader_pose_estimate(sim::Scheme scheme, const control::CoordinationEstimates& est,
                                     const Eigen::Vector3d& sync_offset_n,
                                     const control::ReferenceOffset& offset) {
  const Eigen::Vector3d x_r_shaped = scheme == sim::Scheme::kVirtualVehicle
                                         ? est.x_v_n
                                         : Eigen::Vector3d(est.x_r_n + est.e_n - est.e_hat_n);
  const Eigen::Vector3d x_r = x_r_shaped - sync_offset_n;
  const double psi_m = x_r.z() - offset.heading_offset_rad;
  const Eigen::Vector3d d_b = offset.offset_b();
  Eigen::Vector3d x_m;
  x_m.head<2>() = x_r.head<2>() - model::rotation_nb(psi_m).topLeftCorner<2, 2>() * d_b.head<2>();
  x_m.z() = psi_m;
  return x_m;
}

std::string_view action_name(ais::StationAction a) { return ais::station_action_name(a); }

std::string_view break_away_name(BreakAway b) {
  switch (b) {
    case BreakAway::kNone:
      return "none";
    case BreakAway::kSafePolicy:
      return "safe_policy";
    case BreakAway::kOperator:
      return "operator";
    case BreakAway::kStandby:
      return "standby";
  }
  return "unknown";
}

namespace {

std::string station_text(const control::ReferenceOffset& o) {
  return "distance_m=" + std::to_string(o.distance_m) +
         " bearing_rad=" + std::to_string(o.bearing_rad) +
         " heading_offset_rad=" + std::to_string(o.heading_offset_rad);
}

CommandOutcome applied(std::string detail) { return {true, std::move(detail)}; }
CommandOutcome refused(std::string detail) { return {false, std::move(detail)}; }

}  // namespace

StationControl::StationControl(sim::SimulationSetup setup, const ModeConfig& modes,
                               StationOptions options)
    : setup_(std::move(setup)), modes_(modes), options_(options) {
  validate(modes_);
  if (!std::isfinite(options_.switch_ramp_s) || options_.switch_ramp_s < 0.0) {
    throw std::invalid_argument("switch_ramp_s must be finite and >= 0");
  }
  if (const auto& alt = options_.switch_setup) {
    if (alt->scheme == setup_.scheme || alt->feedback != setup_.feedback) {
      throw std::invalid_argument(
          "switch_config " + alt->scenario_id + ": must name the other scheme than " +
          std::string(scheme_name(setup_.scheme)) + " with the same feedback (" +
          (setup_.feedback == sim::Feedback::kState ? "state" : "output") + ")");
    }
    (void)sim::make_coordination_law(*alt);  // its gains are checked at start, not at a switch
  }
  law_ = sim::make_coordination_law(setup_);
  if (options_.start_standby) {
    const control::ReferenceOffset away = away_from(setup_.reference);
    if (!(away.distance_m > setup_.reference.distance_m)) {
      throw std::invalid_argument(
          "start_standby: the break-away distance " + std::to_string(away.distance_m) +
          " m is not beyond the station's " + std::to_string(setup_.reference.distance_m) +
          " m (set break_away_distance_m)");
    }
    kept_ = setup_.reference;
    glide_to(away);
    broken_ = BreakAway::kStandby;
  }
}

control::ReferenceOffset StationControl::away_from(const control::ReferenceOffset& station) const {
  control::ReferenceOffset away = station;
  away.distance_m =
      modes_.break_away_distance_m > 0.0 ? modes_.break_away_distance_m : 3.0 * station.distance_m;
  return away;
}

std::unique_ptr<control::CoordinationLaw> StationControl::build(sim::Scheme scheme) const {
  sim::SimulationSetup s = setup_;
  if (const auto& alt = options_.switch_setup; alt && alt->scheme == scheme) {
    s.gains = alt->gains;
    s.estimator_initial = alt->estimator_initial;
    s.acceleration_feedforward = alt->acceleration_feedforward;
  }
  s.scheme = scheme;
  s.reference = station();
  return sim::make_coordination_law(s);
}

void StationControl::glide_to(const control::ReferenceOffset& offset) {
  for (control::CoordinationLaw* law : {law_.get(), outgoing_.get()}) {
    if (!law) continue;
    law->front_end().glide_to(offset, control::DynamicSyncParams{});
  }
}

std::optional<std::string> StationControl::check_distance(
    const control::ReferenceOffset& offset) const {
  if (offset.distance_m < setup_.min_separation_m) {
    return "distance_m " + std::to_string(offset.distance_m) + " is under the minimum separation " +
           std::to_string(setup_.min_separation_m) + " m";
  }
  if (guard_) return guard_(offset);
  return std::nullopt;
}

CommandOutcome StationControl::apply(const ais::StationSetpoint& sp, ais::CoordinationMode mode) {
  using A = ais::StationAction;
  const sim::Scheme target_now = pending_.value_or(setup_.scheme);
  if (sp.action != A::kSwitchScheme && sp.scheme != ais::Scheme::kUnspecified &&
      sp.scheme != to_ais(target_now)) {
    return refused("scheme names another scheme than the running " +
                   std::string(scheme_name(target_now)) +
                   " (a scheme change is action switch_scheme)");
  }
  if (sp.feedback != ais::Feedback::kUnspecified && sp.feedback != to_ais(setup_.feedback)) {
    return refused(std::string("feedback cannot change at run time (the vessel's sensors decide "
                               "it; running ") +
                   (setup_.feedback == sim::Feedback::kState ? "state" : "output") + ")");
  }
  const control::ReferenceOffset offset{sp.distance_m, sp.bearing_rad, sp.heading_offset_rad};
  switch (sp.action) {
    case A::kSetStation: {
      if (auto why = check_distance(offset)) return refused(*why);
      if (broken_ != BreakAway::kNone) {
        kept_ = offset;
        return applied("station kept for the approach or rejoin (broken away by " +
                       std::string(break_away_name(broken_)) + ") " + station_text(offset));
      }
      glide_to(offset);
      return applied("gliding to " + station_text(offset));
    }
    case A::kSwitchScheme: {
      const sim::Scheme to = sp.scheme == ais::Scheme::kVirtualVehicle
                                 ? sim::Scheme::kVirtualVehicle
                                 : sim::Scheme::kObserverController;
      if (to == setup_.scheme) {
        if (pending_) {
          pending_.reset();
          return applied("pending switch cancelled: " + std::string(scheme_name(to)) +
                         " stays in charge");
        }
        return applied("no-op: " + std::string(scheme_name(to)) + " is already running");
      }
      if (pending_ == to) {
        return applied("no-op: the switch to " + std::string(scheme_name(to)) + " is pending");
      }
      try {
        (void)build(to);  // refused now, not at the step, if the setup cannot run it
      } catch (const std::invalid_argument& e) {
        return refused(std::string(scheme_name(to)) + " cannot run this setup: " + e.what());
      }
      pending_ = to;
      return applied("switch " + std::string(scheme_name(setup_.scheme)) + " -> " +
                     std::string(scheme_name(to)) +
                     " at the next step with a leader pose (restarted from the measurements, "
                     "thrust cross-faded over " +
                     std::to_string(options_.switch_ramp_s) + " s)");
    }
    case A::kApproach: {
      if (mode == ais::CoordinationMode::kSafe) {
        return refused(
            "approach refused in SAFE: the leader is not seen (approach once it is "
            "back)");
      }
      control::ReferenceOffset to = offset;
      if (broken_ != BreakAway::kNone) {
        to = *kept_;
      } else if (!(offset.distance_m > 0.0)) {
        return refused("not broken away and no station given (distance_m 0)");
      }
      if (auto why = check_distance(to)) return refused(*why);
      const BreakAway was = broken_;
      glide_to(to);
      broken_ = BreakAway::kNone;
      kept_.reset();
      return applied("approach: gliding in to " + station_text(to) +
                     " (was broken away: " + std::string(break_away_name(was)) + ")");
    }
    case A::kBreakAway: {
      if (broken_ == BreakAway::kOperator || broken_ == BreakAway::kStandby) {
        return applied("no-op: already broken away (" + std::string(break_away_name(broken_)) +
                       ") at " + station_text(station()));
      }
      if (broken_ == BreakAway::kSafePolicy) {
        broken_ = BreakAway::kOperator;
        return applied("already broken away by the SAFE policy; now held until an approach");
      }
      const control::ReferenceOffset here = station();
      const control::ReferenceOffset away = away_from(here);
      if (!(away.distance_m > here.distance_m)) {
        return refused("break-away distance " + std::to_string(away.distance_m) +
                       " m is not beyond the station's " + std::to_string(here.distance_m) + " m");
      }
      if (guard_) {
        if (auto why = guard_(away)) return refused("break-away " + *why);
      }
      glide_to(away);
      kept_ = here;
      broken_ = BreakAway::kOperator;
      return applied("gliding out to " + station_text(away) +
                     " (station kept: " + station_text(here) + ")");
    }
  }
  return refused("unknown action");
}

std::optional<CommandOutcome> StationControl::break_away_for_safe() {
  if (broken_ != BreakAway::kNone) return std::nullopt;
  const control::ReferenceOffset here = station();
  const control::ReferenceOffset away = away_from(here);
  try {
    // Glide out (dynamic synchronization from the reference in force), not a step of the
    // reference by 2 d: applied at the next step, on the leader's last course.
    glide_to(away);
  } catch (const std::invalid_argument& e) {
    return refused(e.what());
  }
  kept_ = here;
  broken_ = BreakAway::kSafePolicy;
  return applied("gliding out to " + station_text(away) + " (station kept for the rejoin)");
}

CommandOutcome StationControl::rejoin() {
  // Dynamic-synchronization re-entry: the estimator restarts on the measured state and the
  // reference glides from the actual offset to the station (Sec. 4.5).
  if (outgoing_) {
    notes_.push_back("scheme cross-fade ended by the rejoin: " +
                     std::string(scheme_name(setup_.scheme)) + " alone");
    outgoing_.reset();
    fade_start_s_.reset();
  }
  law_->restart_from_measurements();
  estimator_cold_ = true;
  if (broken_ == BreakAway::kSafePolicy) {
    const control::ReferenceOffset station = *kept_;
    try {
      law_->set_reference(station);
    } catch (const std::invalid_argument& e) {
      return refused(std::string("station restore refused: ") + e.what());
    }
    broken_ = BreakAway::kNone;
    kept_.reset();
    return applied("station restored " + station_text(station));
  }
  if (broken_ != BreakAway::kNone) {
    return applied("break-away station kept (" + std::string(break_away_name(broken_)) +
                   "; an approach brings the kept station back) " + station_text(station()));
  }
  return applied("station " + station_text(station()));
}

void StationControl::join_running_fleet() {
  law_->restart_from_measurements();
  estimator_cold_ = true;
}

control::CoordinationCommand StationControl::step(const control::CoordinationMeasurements& m,
                                                  double dt_s) {
  if (pending_ && m.leader_eta_n) {
    std::unique_ptr<control::CoordinationLaw> incoming = build(*pending_);
    incoming->restart_from_measurements();
    notes_.push_back("scheme switched from=" + std::string(scheme_name(setup_.scheme)) + " to=" +
                     std::string(scheme_name(*pending_)) + " t_s=" + std::to_string(m.t_s) +
                     " (restarted from the measurements; cross-fade " +
                     std::to_string(options_.switch_ramp_s) + " s)");
    if (options_.switch_ramp_s > 0.0) {
      outgoing_ = std::move(law_);
      outgoing_scheme_ = setup_.scheme;
      fade_start_s_ = m.t_s;
    }
    law_ = std::move(incoming);
    setup_.scheme = *pending_;
    pending_.reset();
  }
  control::CoordinationCommand cmd = law_->step(m, dt_s);
  if (outgoing_) {
    const control::CoordinationCommand old = outgoing_->step(m, dt_s);
    const double w = std::clamp((m.t_s - *fade_start_s_) / options_.switch_ramp_s, 0.0, 1.0);
    cmd.tau_b = w * cmd.tau_b + (1.0 - w) * old.tau_b;
    cmd.tau_n = w * cmd.tau_n + (1.0 - w) * old.tau_n;
    if (w >= 1.0) {
      notes_.push_back("scheme cross-fade over t_s=" + std::to_string(m.t_s) + ": " +
                       std::string(scheme_name(outgoing_scheme_)) + " stopped");
      outgoing_.reset();
      fade_start_s_.reset();
    }
  }
  // A restarted estimator (rejoin, join) initialises at its first step with a leader pose;
  // until then its estimates are not the leader's: the previous estimate stands.
  if (m.leader_eta_n) estimator_cold_ = false;
  if (!estimator_cold_) {
    leader_estimate_n_ =
        leader_pose_estimate(setup_.scheme, cmd.estimates, law_->front_end().last_sync_offset_n(),
                             law_->front_end().reference());
  }
  return cmd;
}

std::vector<std::string> StationControl::take_notes() {
  std::vector<std::string> out;
  out.swap(notes_);
  return out;
}

ais::CoordinationStatus make_status(const StatusInput& in) {
  ais::CoordinationStatus s;
  s.vessel_mmsi = in.ids.vessel_mmsi;
  s.follower_id = in.follower_id;
  s.leader_mmsi = in.ids.leader_mmsi;
  s.sequence_number = in.sequence_number;
  s.source_time_ns = in.source_time_ns;
  s.mode = in.mode;
  s.scheme = to_ais(in.scheme);
  s.feedback = to_ais(in.feedback);
  s.reference_distance_m = in.offset.distance_m;
  s.reference_bearing_rad = in.offset.bearing_rad;
  s.reference_heading_offset_rad = in.offset.heading_offset_rad;
  if (in.own && in.newest_leader) {
    const Eigen::Vector3d x_m =
        leader_pose_at(*in.newest_leader, in.previous_leader, in.own->source_time_ns);
    const Eigen::Vector3d x_r = control::reference_pose(x_m, in.offset);
    const LeaderFrameError e = leader_frame_error(in.own->eta_n - x_r, x_m.z());
    s.along_error_m = e.along_m;
    s.across_error_m = e.across_m;
    s.heading_error_rad = e.heading_rad;
  }
  if (in.command && in.newest_leader) {
    const double psi_m = in.newest_leader->eta_n.z();
    const Eigen::Vector3d nu_m =
        leader_body_velocity(in.command->estimates.x_dot_r_hat_n, psi_m, in.offset);
    s.leader_surge_mps = nu_m.x();
    s.leader_sway_mps = nu_m.y();
    s.leader_yaw_rate_radps = nu_m.z();
  }
  if (in.newest_leader) {
    const double age_s =
        static_cast<double>(in.source_time_ns - in.newest_leader->source_time_ns) * 1e-9;
    s.report_age_s = age_s > 0.0 ? age_s : 0.0;
  }
  s.report_rate_hz = in.report_rate_hz;
  if (in.leader_counts) {
    s.reports_received = in.leader_counts->accepted;
    s.reports_rejected = in.leader_counts->errors();
    s.reports_lost = in.leader_counts->lost;
  }
  if (in.own_counts) {
    s.own_states_received = in.own_counts->accepted;
    s.own_states_rejected = in.own_counts->errors();
    s.own_states_lost = in.own_counts->lost;
  }
  if (in.setpoint_counts) s.setpoints_rejected = in.setpoint_counts->errors();
  s.setpoints_applied = in.setpoints_applied;
  s.setpoints_refused = in.setpoints_refused;
  s.commands_sent = in.commands_sent;
  s.saturated_x = in.saturated[0];
  s.saturated_y = in.saturated[1];
  s.saturated_z = in.saturated[2];
  s.saturation_fraction = in.saturation_fraction;
  if (in.leader_estimate_n && in.frame && in.leader_estimate_n->allFinite()) {
    const ais::GeoPoint p = in.frame->to_geodetic_2d(in.leader_estimate_n->head<2>());
    s.leader_estimate_valid = true;
    s.leader_estimate_latitude_deg = p.latitude_deg;
    s.leader_estimate_longitude_deg = p.longitude_deg;
    s.leader_estimate_heading_rad =
        ais::wrap_rad_2pi(in.frame->heading_at(p, in.leader_estimate_n->z()));
  }
  s.broken_away = in.broken_away;
  return s;
}

}  // namespace alongside::follower
