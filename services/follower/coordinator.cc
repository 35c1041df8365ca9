// The follower's control step, apart from DDS (coordinator.h). Moved from main.cc's loop
// (issue 8) in the same order of operations, so the live follower behaves as before.
#include "services/follower/coordinator.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace alongside::follower {
namespace {

/// follower::validate(config.modes) before any member is built from it.
const FollowerConfig& validated(const FollowerConfig& config) {
  validate(config.modes);
  if (config.period_ns <= 0) {
    throw std::invalid_argument("control period_ns must be > 0, got " +
                                std::to_string(config.period_ns));
  }
  return config;
}

}  // namespace

Coordinator::Coordinator(const FollowerConfig& config, const ais::LocalNedFrame& frame)
    : config_(validated(config)),
      frame_(frame),
      dt_s_(static_cast<double>(config.period_ns) * 1e-9),
      gate_(frame_, config.ids, config.limits),
      setpoint_gate_(config.ids, config.limits),
      station_(config.setup, config.modes, config.station_options),
      machine_(config.modes) {}

// ---- input side ----------------------------------------------------------------------------

Verdict<LeaderFix> Coordinator::on_report(const ais::PositionReport& report,
                                          std::optional<std::int64_t> now_unix_ns) {
  Verdict<LeaderFix> v = gate_.accept(report, now_unix_ns);
  if (v) {
    previous_leader_ = newest_leader_;
    newest_leader_ = v.value;
    fresh_leader_ = v.value;
    reports_.on_report(v.value->source_time_ns);
  }
  return v;
}

Verdict<OwnFix> Coordinator::on_own_state(const ais::OwnShipState& state,
                                          std::optional<std::int64_t> now_unix_ns) {
  Verdict<OwnFix> v = gate_.accept(state, now_unix_ns);
  if (v) {
    previous_own_ = own_;
    own_ = v.value;
  }
  return v;
}

Verdict<control::ReferenceOffset> Coordinator::on_setpoint(const ais::StationSetpoint& setpoint,
                                                           std::optional<std::int64_t> now_unix_ns,
                                                           std::string origin) {
  ++setpoints_taken_;
  Verdict<control::ReferenceOffset> v = setpoint_gate_.accept(setpoint, now_unix_ns);
  if (v) pending_.push_back(PendingSetpoint{setpoint, *v.value, std::move(origin)});
  return v;
}

StepInputs Coordinator::take_inputs(std::int64_t k, std::int64_t now_unix_ns,
                                    const LinkEvents& events) {
  StepInputs in;
  in.k = k;
  in.now_unix_ns = now_unix_ns;
  in.events = events;
  const double t_s = static_cast<double>(k * config_.period_ns) * 1e-9;
  in.assembly = assemble(t_s, fresh_leader_, newest_leader_.has_value(), own_, station_.feedback());
  if (in.assembly.measurements) {
    fresh_leader_.reset();
    between_samples(*in.assembly.measurements, config_.between, now_unix_ns, newest_leader_,
                    previous_leader_, *own_, previous_own_, config_.modes.safe_after_s);
    add_reported_rates(*in.assembly.measurements, newest_leader_, *own_);
    if (machine_.mode() == ais::CoordinationMode::kSafe) {
      hold_last_course(*in.assembly.measurements, now_unix_ns, newest_leader_, previous_leader_,
                       config_.modes.safe_after_s);
    }
  }
  in.newest_leader = newest_leader_;
  in.previous_leader = previous_leader_;
  in.own = own_;
  in.setpoints.swap(pending_);
  in.setpoints_taken = setpoints_taken_;
  return in;
}

StatusInput Coordinator::status_input() const {
  StatusInput in;
  in.ids = config_.ids;
  in.follower_id = config_.follower_id;
  in.mode = machine_.mode();
  in.scheme = station_.scheme();
  in.feedback = station_.feedback();
  in.command = last_command_;
  in.newest_leader = step_newest_leader_;
  in.previous_leader = step_previous_leader_;
  in.own = own_;
  in.offset = station_.station();
  in.leader_estimate_n = station_.leader_estimate_n();
  in.frame = &frame_;
  in.broken_away = station_.broken_away() != BreakAway::kNone;
  in.setpoints_applied = setpoints_applied_;
  in.setpoints_refused = setpoints_refused_;
  in.saturated = last_saturated_;
  in.leader_counts = &gate_.leader_counts();
  in.own_counts = &gate_.own_counts();
  in.setpoint_counts = &setpoint_gate_.counts();
  in.report_rate_hz = reports_.report_rate_hz();
  in.saturation_fraction = saturation_.saturation_fraction();
  return in;
}

// ---- control side --------------------------------------------------------------------------

void Coordinator::join_running_fleet() {
  machine_.join_running_fleet();
  station_.join_running_fleet();
}

StepOutput Coordinator::step(std::int64_t k, std::int64_t now_unix_ns, const LinkEvents& events) {
  return step(take_inputs(k, now_unix_ns, events));
}

StepOutput Coordinator::step(StepInputs in) {
  StepOutput out;
  out.k = in.k;
  out.t_s = static_cast<double>(in.k * config_.period_ns) * 1e-9;
  out.now_unix_ns = in.now_unix_ns;
  const double t_s = out.t_s;
  step_newest_leader_ = in.newest_leader;
  step_previous_leader_ = in.previous_leader;

  for (const PendingSetpoint& p : in.setpoints) {
    // The gate's decoding (p.offset) is not used: StationControl reads the message's fields.
    SetpointOutcome o;
    o.setpoint = p.setpoint;
    o.origin = p.origin;
    o.mode = machine_.mode();
    o.outcome = station_.apply(p.setpoint, machine_.mode());
    o.broken_away = station_.broken_away();
    if (o.outcome.applied) {
      ++setpoints_applied_;
    } else {
      ++setpoints_refused_;
    }
    out.setpoints.push_back(std::move(o));
  }

  // ---- step --------------------------------------------------------------------------------
  const std::optional<control::CoordinationMeasurements>& measurements = in.assembly.measurements;
  const double report_age_s =
      in.newest_leader
          ? static_cast<double>(in.now_unix_ns - in.newest_leader->source_time_ns) * 1e-9
          : 0.0;
  if (!measurements) {
    if (in.assembly.waiting != waiting_) out.waiting_change = in.assembly.waiting;
    waiting_ = in.assembly.waiting;
  } else {
    if (waiting_ != Waiting::kNone) out.waiting_change = Waiting::kNone;
    waiting_ = Waiting::kNone;
    try {
      last_command_ = station_.step(*measurements, dt_s_);
      out.notes = station_.take_notes();
    } catch (const std::invalid_argument& e) {
      out.failure = StepFailure{"scheme_failed", e.what()};
      return out;
    }
    if (!last_command_->tau_b.allFinite()) {
      out.failure = StepFailure{"non_finite", {}};
      return out;
    }
    ++steps_;
    out.stepped = true;
    last_saturated_ = saturation(last_command_->tau_b, config_.setup.follower_thrust_limits);
    saturation_.on_step(last_saturated_[0] || last_saturated_[1] || last_saturated_[2]);
  }

  // ---- modes (ModeMachine) -----------------------------------------------------------------
  const std::optional<LeaderFrameError> error_now =
      measured_error(in.newest_leader, in.previous_leader, in.own, station_.station());
  const std::optional<double> error_m =
      error_now ? std::optional<double>(std::hypot(error_now->along_m, error_now->across_m))
                : std::nullopt;
  out.mode_change = machine_.step(
      t_s, measurements.has_value(),
      in.newest_leader ? std::optional<double>(report_age_s) : std::nullopt, error_m, in.events);
  if (out.mode_change) {
    const bool to_safe = out.mode_change->to == ais::CoordinationMode::kSafe;
    if (to_safe && config_.modes.safe_policy == SafePolicy::kBreakAway) {
      SafeBreakAway b;
      b.outcome = station_.break_away_for_safe();
      b.distance_m = station_.station().distance_m;
      b.broken_away = station_.broken_away();
      out.safe_break_away = std::move(b);
    }
    if (out.mode_change->to == ais::CoordinationMode::kReentering) {
      rejoin_from_tau_ = last_sent_tau_;
      out.rejoin = station_.rejoin();
    }
  }
  if (measurements && machine_.commanding(t_s)) {
    Eigen::Vector3d tau_b = last_command_->tau_b * machine_.thrust_scale(t_s);
    const double w = machine_.rejoin_weight(t_s);
    if (w < 1.0) tau_b = w * tau_b + (1.0 - w) * rejoin_from_tau_;
    ais::ThrustCommand cmd = make_command(
        config_.ids, config_.follower_id, static_cast<std::uint64_t>(in.k), in.now_unix_ns,
        config_.valid_for_ns, in.newest_leader ? in.newest_leader->source_time_ns : 0, tau_b);
    cmd.own_state_time_ns = in.own ? in.own->source_time_ns : 0;
    cmd.setpoints_taken = in.setpoints_taken;
    last_sent_tau_ = tau_b;
    out.command = cmd;
  } else {
    last_sent_tau_.setZero();
  }
  return out;
}

}  // namespace alongside::follower
