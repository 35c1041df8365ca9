#include "services/follower/follower_core.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/model/angles.h"
#include "common/model/rotation.h"

namespace alongside::follower {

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

Verdict<LeaderFix> SampleGate::accept(const ais::PositionReport& report) {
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
  if (newest_leader_) leader_.lost += report.sequence_number - newest_leader_->sequence_number - 1;
  newest_leader_ = Newest{report.sequence_number, report.source_time_ns};
  ++leader_.accepted;
  out.sequence_number = report.sequence_number;
  out.source_time_ns = report.source_time_ns;
  Verdict<LeaderFix> v;
  v.value = out;
  return v;
}

Verdict<OwnFix> SampleGate::accept(const ais::OwnShipState& state) {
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
  const double ahead_s = static_cast<double>(time_ns - newest.source_time_ns) * 1e-9;
  if (!(ahead_s > 0.0)) return newest.eta_n;
  if (newest.eta_dot_n) return newest.eta_n + *newest.eta_dot_n * ahead_s;
  if (!previous || previous->source_time_ns >= newest.source_time_ns) return newest.eta_n;
  const double span_s =
      static_cast<double>(newest.source_time_ns - previous->source_time_ns) * 1e-9;
  Eigen::Vector3d delta = newest.eta_n - previous->eta_n;
  delta.z() = model::wrap_to_pi(delta.z());
  return newest.eta_n + delta * (ahead_s / span_s);
}

void between_samples(control::CoordinationMeasurements& m, BetweenSamples mode,
                     std::int64_t now_unix_ns, const std::optional<LeaderFix>& newest,
                     const std::optional<LeaderFix>& previous, const OwnFix& own,
                     const std::optional<OwnFix>& previous_own) {
  if (mode == BetweenSamples::kHold) return;
  m.follower_eta_n = own_pose_at(own, previous_own, now_unix_ns);
  if (!newest) return;
  const bool have_two = previous && previous->source_time_ns < newest->source_time_ns;
  if (!have_two && !newest->ground_velocity_n) return;  // nothing to dead-reckon with
  const double horizon_ns =
      have_two ? kExtrapolateIntervals *
                     static_cast<double>(newest->source_time_ns - previous->source_time_ns)
               : kPredictAfterS * 1e9;
  if (static_cast<double>(now_unix_ns - newest->source_time_ns) > horizon_ns) return;
  m.leader_eta_n = leader_pose_at(*newest, previous, now_unix_ns);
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
  const bool have_two = previous && previous->source_time_ns < newest.source_time_ns;
  const double ahead_s = static_cast<double>(time_ns - newest.source_time_ns) * 1e-9;
  // Finite difference of the two newest fixes, per second (heading unwrapped).
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
  if (have_two) {
    const double span_s =
        static_cast<double>(newest.source_time_ns - previous->source_time_ns) * 1e-9;
    rate = newest.eta_n - previous->eta_n;
    rate.z() = model::wrap_to_pi(rate.z());
    rate /= span_s;
  }
  if (ahead_s < 0.0)
    return have_two ? Eigen::Vector3d(newest.eta_n + rate * ahead_s) : newest.eta_n;
  if (newest.ground_velocity_n) rate.head<2>() = *newest.ground_velocity_n;
  if (newest.rate_of_turn_radps) rate.z() = *newest.rate_of_turn_radps;
  return newest.eta_n + rate * ahead_s;
}

ais::CoordinationMode mode_for(bool have_command, double report_age_s) {
  if (!have_command) return ais::CoordinationMode::kWaiting;
  if (report_age_s <= kPredictAfterS) return ais::CoordinationMode::kCoordinating;
  if (report_age_s <= kSafeAfterS) return ais::CoordinationMode::kPredicting;
  return ais::CoordinationMode::kSafe;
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
