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
  }
  return "unknown";
}

std::uint64_t StreamCounts::errors() const {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < kRejectCount; ++i) {
    const auto r = static_cast<Reject>(i);
    if (r != Reject::kOwnVessel && r != Reject::kOtherVessel) n += rejected[i];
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
  const ais::Result<ais::PositionFix> fix = ais::decode(report);
  if (!fix) return reject<LeaderFix>(leader_, Reject::kInvalid, fix.error().message());
  if (report.mmsi == ids_.vessel_mmsi) return reject<LeaderFix>(leader_, Reject::kOwnVessel);
  if (report.mmsi != ids_.leader_mmsi) {
    return reject<LeaderFix>(leader_, Reject::kUnexpectedMmsi,
                             "mmsi " + std::to_string(report.mmsi));
  }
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

Verdict<control::ReferenceOffset> SetpointGate::accept(const ais::StationSetpoint& setpoint) {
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

std::string_view mode_name(ais::CoordinationMode m) {
  switch (m) {
    case ais::CoordinationMode::kUnspecified:
      return "unspecified";
    case ais::CoordinationMode::kWaiting:
      return "waiting";
    case ais::CoordinationMode::kCoordinating:
      return "coordinating";
    case ais::CoordinationMode::kPredicting:
      return "coasting";
    case ais::CoordinationMode::kSafe:
      return "safe";
    case ais::CoordinationMode::kReentering:
      return "rejoining";
  }
  return "unknown";
}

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
  return s;
}

}  // namespace alongside::follower
