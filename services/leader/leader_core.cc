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
  ais::PositionFix fix;
  fix.mmsi = mmsi;
  fix.ais_class = ais::AisClass::kA;
  fix.sequence_number = sequence_number;
  fix.source_time_ns = source_time_ns;
  fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  fix.rate_of_turn_radps = x.nu_b.z();
  const Eigen::Vector3d eta_dot_n = x.eta_dot_n();
  const double sog_mps = eta_dot_n.head<2>().norm();
  fix.sog_mps = sog_mps;
  fix.position_accuracy_high = true;
  const ais::GeoPoint point = frame.to_geodetic_2d(x.eta_n.head<2>());
  fix.position = point;
  if (sog_mps >= kCourseMinSpeedMps) {
    const double chi_frame_rad = std::atan2(eta_dot_n.y(), eta_dot_n.x());
    fix.cog_rad = ais::wrap_rad_2pi(frame.heading_at(point, chi_frame_rad));
  }
  fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(point, x.eta_n.z()));
  fix.utc_second = ais::utc_second_of(source_time_ns);
  fix.special_manoeuvre = false;
  fix.raim = false;
  return fix;
}

ais::StaticVoyageData static_voyage_data(const ShipIdentity& ship, std::uint64_t sequence_number,
                                         std::int64_t source_time_ns) {
  ais::StaticVoyageData d;
  d.mmsi = ship.mmsi;
  d.ais_class = ais::AisClass::kA;
  d.sequence_number = sequence_number;
  d.source_time_ns = source_time_ns;
  d.imo = 0;
  d.call_sign = ship.call_sign;
  d.name = ship.name;
  d.ship_type = 35;
  d.to_bow_m = 34;
  d.to_stern_m = 34;
  d.to_port_m = 6;
  d.to_starboard_m = 6;
  d.epfd_type = 1;
  return d;
}

}  // namespace alongside::leader
