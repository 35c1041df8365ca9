#include "services/leader/leader_core.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/ais/units.h"
#include "common/model/disturbances.h"

namespace alongside::leader {

namespace {

double plant_step(const sim::SimulationSetup& setup) {
  if (!std::isfinite(setup.plant_rate_hz) || !(setup.plant_rate_hz > 0.0)) {
    throw std::invalid_argument("leader: plant_rate_hz must be finite and > 0, got " +
                                std::to_string(setup.plant_rate_hz));
  }
  return 1.0 / setup.plant_rate_hz;
}

}  // namespace

LeaderTwin::LeaderTwin(const sim::SimulationSetup& setup)
    : model_(setup.leader_params),
      autopilot_(model_, setup.leader_plan, setup.leader_autopilot, setup.leader_thrust_limits),
      dt_p_s_(plant_step(setup)),
      state_(setup.leader_initial) {}

model::VesselState LeaderTwin::step(const model::VesselState& x, double t_s, double dt_s) const {
  const Eigen::Vector3d tau_b = autopilot_.thrust_b(t_s, x.eta_n, x.eta_dot_n());
  return model::step_rk4(model_, x, tau_b, Eigen::Vector3d::Zero(), model::OceanCurrent{}, t_s,
                         dt_s);
}

void LeaderTwin::advance_to(double t_s) {
  // A step counts as reached when it lies within 1e-9 steps of t_s (n dt_p rounding).
  const auto target = static_cast<std::int64_t>(std::floor(t_s / dt_p_s_ + 1e-9));
  while (steps_ < target) {
    state_ = step(state_, time_s(), dt_p_s_);
    ++steps_;
  }
}

model::VesselState LeaderTwin::state_at(double t_s) {
  advance_to(t_s);
  const double rest_s = t_s - time_s();
  if (rest_s <= 1e-9 * dt_p_s_) return state_;
  return step(state_, time_s(), rest_s);
}

ais::PositionFix position_fix(const model::VesselState& x, const ais::LocalNedFrame& frame,
                              std::uint32_t mmsi, std::uint64_t sequence_number,
                              std::int64_t source_time_ns) {
  return service::position_fix(x, frame, mmsi, sequence_number, source_time_ns,
                               ais::NavigationStatus::kUnderWayUsingEngine);
}

ais::StaticVoyageData static_voyage_data(const ShipIdentity& ship, std::uint64_t sequence_number,
                                         std::int64_t source_time_ns) {
  constexpr service::Hull kHull{
      .ship_type = 35, .to_bow_m = 34, .to_stern_m = 34, .to_port_m = 6, .to_starboard_m = 6};
  return service::static_voyage_data(ship, kHull, sequence_number, source_time_ns);
}

}  // namespace alongside::leader
