#pragma once
// The math of alongside-leader, apart from its DDS shell (style.md "Math apart from
// middleware"): the leader plant under its own autopilot, and the AIS position fix of its state.
// Eigen, model, control and ais only; no DDS, no logging.

#include <cstdint>
#include <string>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/ais/position_fix.h"
#include "common/control/leader_autopilot.h"
#include "common/model/plant.h"
#include "common/model/vessel.h"
#include "common/sim/simulation.h"
#include "services/common/ship.h"

namespace alongside::leader {

/// The leader ship of a scenario: its plant (model::step_rk4) under control::LeaderAutopilot
/// on the scenario's plan, integrated by classic RK4 at the plant rate, no disturbances (as
/// the leader in sim::run). Time starts at 0 in the setup's initial state.
///
/// advance_to(t_s) commits whole plant steps n dt_p <= t_s (dt_p = 1 / plant_rate_hz); when
/// t_s falls between steps, state_at() adds one partial RK4 step from the last committed one,
/// so a report is exact at any rate and the plant grid stays the simulator's.
/// Not copyable (the autopilot refers to the model it holds).
class LeaderTwin {
 public:
  /// @throws std::invalid_argument if setup.plant_rate_hz is not finite and > 0.
  explicit LeaderTwin(const sim::SimulationSetup& setup);
  LeaderTwin(const LeaderTwin&) = delete;
  LeaderTwin& operator=(const LeaderTwin&) = delete;

  /// Integrates forward to the last plant step at or before t_s (s, >= time_s()).
  void advance_to(double t_s);
  /// The state at t_s >= time_s() (s): advance_to(t_s), then a partial step if needed.
  model::VesselState state_at(double t_s);

  /// Time of the last committed plant step, s.
  double time_s() const { return static_cast<double>(steps_) * dt_p_s_; }
  const model::VesselState& state() const { return state_; }
  double plant_step_s() const { return dt_p_s_; }

 private:
  model::VesselState step(const model::VesselState& x, double t_s, double dt_s) const;

  model::VesselModel model_;
  control::LeaderAutopilot autopilot_;
  double dt_p_s_;
  std::int64_t steps_ = 0;
  model::VesselState state_;
};

/// What the leader says about itself besides its motion.
using ShipIdentity = service::ShipIdentity;

/// The AIS class A position fix of the leader in state x (service::position_fix, see
/// services/common/ship.h), navigation status 0 (under way using engine).
ais::PositionFix position_fix(const model::VesselState& x, const ais::LocalNedFrame& frame,
                              std::uint32_t mmsi, std::uint64_t sequence_number,
                              std::int64_t source_time_ns);

/// Below this speed over ground (m/s) the course is reported n/a.
inline constexpr double kCourseMinSpeedMps = service::kCourseMinSpeedMps;

/// The leader's AIS message 5 (class A static and voyage data). Hull: Cybership III
/// (vessel.h, the 1:30 model of the main ship: 2.27 m long, about 0.4 m beam) at full scale,
/// 68 m x 12 m, with the GNSS antenna (the AIS reference point, here the point the plant
/// moves) at midships on the centreline: to_bow 34, to_stern 34, to_port 6,
/// to_starboard 6 m. Ship type 35 (military operations: a navy main ship receiving a
/// replenishment), EPFD 1 (GPS), IMO, ETA, draught and destination n/a.
ais::StaticVoyageData static_voyage_data(const ShipIdentity& ship, std::uint64_t sequence_number,
                                         std::int64_t source_time_ns);

}  // namespace alongside::leader
