#include "services/vessel/vessel_core.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "common/ais/units.h"
#include "common/ais/validate.h"

namespace alongside::vessel {

namespace {

double plant_step(const sim::SimulationSetup& setup) {
  if (!std::isfinite(setup.plant_rate_hz) || !(setup.plant_rate_hz > 0.0)) {
    throw std::invalid_argument("vessel: plant_rate_hz must be finite and > 0, got " +
                                std::to_string(setup.plant_rate_hz));
  }
  return 1.0 / setup.plant_rate_hz;
}

// The first seed sim::run draws from setup.seed (its follower force bias): the same SplitMix64
// step as common/sim/simulation.cc, so the bias stream is the simulator's.
std::uint64_t bias_seed(std::uint64_t seed) {
  std::uint64_t z = (seed += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::int64_t positive_timeout(std::int64_t timeout_ns) {
  if (timeout_ns <= 0) {
    throw std::invalid_argument("vessel: command timeout must be > 0 ns, got " +
                                std::to_string(timeout_ns));
  }
  return timeout_ns;
}

}  // namespace

const char* verdict_name(CommandVerdict v) {
  switch (v) {
    case CommandVerdict::kAccepted:
      return "accepted";
    case CommandVerdict::kOtherMmsi:
      return "other_mmsi";
    case CommandVerdict::kNonFinite:
      return "non_finite";
    case CommandVerdict::kInvalid:
      return "invalid";
    case CommandVerdict::kOld:
      return "old";
    case CommandVerdict::kExpired:
      return "expired";
    case CommandVerdict::kOtherFollower:
      return "other_follower";
  }
  return "unknown";
}

VesselTwin::VesselTwin(const sim::SimulationSetup& setup, std::uint32_t mmsi,
                       std::int64_t epoch_unix_ns, std::int64_t command_timeout_ns,
                       std::int64_t ramp_down_ns)
    : model_(setup.follower_params),
      limits_(setup.follower_thrust_limits),
      current_(setup.environment.current),
      bias_signal_b_(setup.environment.bias_b),
      bias_(setup.environment.bias_b, setup.environment.bias_noise_sigma_b,
            setup.environment.bias_clip_sigmas, bias_seed(setup.seed)),
      mmsi_(mmsi),
      epoch_unix_ns_(epoch_unix_ns),
      command_timeout_ns_(positive_timeout(command_timeout_ns)),
      ramp_down_ns_(ramp_down_ns > 0 ? ramp_down_ns : 0),
      dt_p_s_(plant_step(setup)),
      state_(setup.follower_initial) {}

std::optional<std::string> CommandOrigin::on_applied(const std::string& origin) {
  if (!any_) {
    any_ = true;
    current_ = origin;
    return std::nullopt;
  }
  if (origin == current_) return std::nullopt;
  std::string previous = std::move(current_);
  current_ = origin;
  ++changes_;
  return previous;
}

CommandVerdict VesselTwin::offer(const ais::ThrustCommand& c, std::int64_t now_ns) {
  CommandVerdict v = CommandVerdict::kAccepted;
  if (c.vessel_mmsi != mmsi_) {
    v = CommandVerdict::kOtherMmsi;
  } else if (!std::isfinite(c.force_x_n) || !std::isfinite(c.force_y_n) ||
             !std::isfinite(c.moment_z_nm)) {
    v = CommandVerdict::kNonFinite;
  } else if (!ais::validate(c)) {
    v = CommandVerdict::kInvalid;
  } else if (command_ && c.follower_id != command_->follower_id && fresh_at(now_ns)) {
    v = CommandVerdict::kOtherFollower;
  } else if (command_ && std::tie(c.source_time_ns, c.sequence_number) <=
                             std::tie(command_->source_time_ns, command_->sequence_number)) {
    v = CommandVerdict::kOld;
  } else if (c.source_time_ns - epoch_unix_ns_ + c.valid_for_ns <= now_ns) {
    v = CommandVerdict::kExpired;
  }
  switch (v) {
    case CommandVerdict::kAccepted:
      ++counts_.accepted;
      command_ = c;
      schedule_.push_back(c);  // accepted ones are strictly newer: the schedule stays sorted
      break;
    case CommandVerdict::kOtherMmsi:
      ++counts_.other_mmsi;
      break;
    case CommandVerdict::kNonFinite:
      ++counts_.non_finite;
      break;
    case CommandVerdict::kInvalid:
      ++counts_.invalid;
      break;
    case CommandVerdict::kOld:
      ++counts_.old;
      break;
    case CommandVerdict::kExpired:
      ++counts_.expired;
      break;
    case CommandVerdict::kOtherFollower:
      ++counts_.other_follower;
      break;
  }
  return v;
}

const ais::ThrustCommand* VesselTwin::command_in_force(std::int64_t t_ns) const {
  for (auto it = schedule_.rbegin(); it != schedule_.rend(); ++it) {
    if (it->source_time_ns - epoch_unix_ns_ <= t_ns) return &*it;
  }
  return nullptr;
}

bool VesselTwin::fresh_at(std::int64_t t_ns) const {
  const ais::ThrustCommand* c = command_in_force(t_ns);
  if (c == nullptr) return false;
  const std::int64_t source_ns = c->source_time_ns - epoch_unix_ns_;
  return t_ns - source_ns <= command_timeout_ns_ && t_ns < source_ns + c->valid_for_ns;
}

AppliedThrust VesselTwin::thrust_at(std::int64_t t_ns) const {
  AppliedThrust out;
  const ais::ThrustCommand* in_force = command_in_force(t_ns);
  if (in_force == nullptr) return out;
  const ais::ThrustCommand& c = *in_force;
  out.tau_b = Eigen::Vector3d(c.force_x_n, c.force_y_n, c.moment_z_nm);
  if (!fresh_at(t_ns)) {
    const std::int64_t source_ns = c.source_time_ns - epoch_unix_ns_;
    const std::int64_t stale_from_ns =
        std::min(source_ns + command_timeout_ns_, source_ns + c.valid_for_ns);
    const double left = ramp_down_ns_ > 0 ? 1.0 - static_cast<double>(t_ns - stale_from_ns) /
                                                      static_cast<double>(ramp_down_ns_)
                                          : 0.0;
    if (!(left > 0.0)) {
      out.tau_b.setZero();
      return out;
    }
    out.tau_b *= std::min(left, 1.0);
    out.ramping = true;
    if (limits_) out.saturated = model::saturate(out.tau_b, *limits_);
    return out;
  }
  out.stale = false;
  if (limits_) out.saturated = model::saturate(out.tau_b, *limits_);
  return out;
}

void VesselTwin::advance_to(double t_s) {
  // A step counts as reached when it lies within 1e-9 steps of t_s (n dt_p rounding).
  const auto target = static_cast<std::int64_t>(std::floor(t_s / dt_p_s_ + 1e-9));
  while (steps_ < target) {
    const double tp = time_s();
    const Eigen::Vector3d tau_b = thrust_at(std::llround(tp * 1e9)).tau_b;
    const Eigen::Vector3d w_b = bias_.sample(tp);
    state_ = model::step_rk4(model_, state_, tau_b, w_b, current_, tp, dt_p_s_);
    ++steps_;
    // A command superseded before the plant's time can never be in force again.
    const auto now_ns = static_cast<std::int64_t>(std::llround(time_s() * 1e9));
    while (schedule_.size() >= 2 && schedule_[1].source_time_ns - epoch_unix_ns_ <= now_ns) {
      schedule_.pop_front();
    }
  }
}

model::VesselState VesselTwin::state_at(double t_s) {
  advance_to(t_s);
  const double rest_s = t_s - time_s();
  if (rest_s <= 1e-9 * dt_p_s_) return state_;
  const double tp = time_s();
  const Eigen::Vector3d tau_b = thrust_at(std::llround(tp * 1e9)).tau_b;
  return model::step_rk4(model_, state_, tau_b, bias_signal_b_.at(tp), current_, tp, rest_s);
}

model::VesselState VesselTwin::predict_state_at(double t_s) const {
  model::ForceBias bias = bias_;
  model::VesselState x = state_;
  std::int64_t steps = steps_;
  const auto target = static_cast<std::int64_t>(std::floor(t_s / dt_p_s_ + 1e-9));
  while (steps < target) {
    const double tp = static_cast<double>(steps) * dt_p_s_;
    const Eigen::Vector3d tau_b = thrust_at(std::llround(tp * 1e9)).tau_b;
    x = model::step_rk4(model_, x, tau_b, bias.sample(tp), current_, tp, dt_p_s_);
    ++steps;
  }
  const double tp = static_cast<double>(steps) * dt_p_s_;
  const double rest_s = t_s - tp;
  if (rest_s <= 1e-9 * dt_p_s_) return x;
  const Eigen::Vector3d tau_b = thrust_at(std::llround(tp * 1e9)).tau_b;
  return model::step_rk4(model_, x, tau_b, bias_signal_b_.at(tp), current_, tp, rest_s);
}

ais::OwnShipFix own_ship_fix(const model::VesselState& x, const ais::LocalNedFrame& frame,
                             std::uint32_t mmsi, std::uint64_t sequence_number,
                             std::int64_t source_time_ns, bool stale) {
  ais::OwnShipFix out;
  out.position = service::position_fix(x, frame, mmsi, sequence_number, source_time_ns,
                                       stale ? ais::NavigationStatus::kNotUnderCommand
                                             : ais::NavigationStatus::kUnderWayUsingEngine);
  out.velocity_uv_b_mps = x.nu_b.head<2>();
  out.yaw_rate_radps = x.nu_b.z();
  return out;
}

ais::StaticVoyageData static_voyage_data(const ShipIdentity& ship, std::uint64_t sequence_number,
                                         std::int64_t source_time_ns) {
  constexpr service::Hull kHull{
      .ship_type = 90, .to_bow_m = 44, .to_stern_m = 44, .to_port_m = 10, .to_starboard_m = 10};
  return service::static_voyage_data(ship, kHull, sequence_number, source_time_ns);
}

}  // namespace alongside::vessel
