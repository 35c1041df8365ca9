#pragma once
// The math of alongside-vessel, apart from its DDS shell (style.md "Math apart from
// middleware"): the supply vessel's plant under the thrust commands it accepts, with the
// scenario's saturation and disturbances, and the own-ship fix of its state.
// Eigen, model, sim and ais only; no DDS, no logging, no clock.
//
// Time: everything here is scenario time in ns since the shared epoch (t = 0 is the epoch of
// the ScaledClock, source_time_ns = epoch_unix_ns + t_ns). Commands carry Unix ns; the twin
// converts them with the epoch it was given.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/ais/position_fix.h"
#include "common/model/disturbances.h"
#include "common/model/plant.h"
#include "common/model/vessel.h"
#include "common/sim/simulation.h"
#include "services/common/ship.h"

namespace alongside::vessel {

/// What offer() did with a ThrustCommand. Everything but kAccepted is a drop.
enum class CommandVerdict {
  kAccepted,
  kOtherMmsi,      ///< vessel_mmsi is not this vessel's
  kNonFinite,      ///< a non-finite force or moment
  kInvalid,        ///< other validate() failures (validity window <= 0, negative source time)
  kOld,            ///< not newer than the newest applied, by (source time, sequence): duplicate or
                   ///< out of order
  kExpired,        ///< source_time_ns + valid_for_ns already passed when it arrived
  kOtherFollower,  ///< from another follower instance while the one in command is fresh: two
                   ///< controllers for one ship (reported); a handover needs the first to
                   ///< go stale
};

/// Stable lower-case name of a verdict, for logs ("accepted", "other_mmsi", ...).
const char* verdict_name(CommandVerdict v);

/// Commands offered so far, by verdict.
struct CommandCounts {
  std::uint64_t accepted = 0;
  std::uint64_t other_mmsi = 0;
  std::uint64_t non_finite = 0;
  std::uint64_t invalid = 0;
  std::uint64_t old = 0;
  std::uint64_t expired = 0;
  std::uint64_t other_follower = 0;
  std::uint64_t dropped() const {
    return other_mmsi + non_finite + invalid + old + expired + other_follower;
  }
};

/// The thrust in force at one scenario time.
struct AppliedThrust {
  Eigen::Vector3d tau_b = Eigen::Vector3d::Zero();  ///< after saturation; 0 when stale
  bool stale = true;       ///< no fresh command (never had one, timed out or window expired)
  bool ramping = false;    ///< stale, and tau_b is the last command ramping down to zero
  bool saturated = false;  ///< the commanded thrust was clipped
};

/// The supply vessel of a scenario: the follower part of the SimulationSetup (parameters,
/// initial state, thrust limits, current and force bias) integrated by classic RK4 at the
/// plant rate exactly as sim::run integrates its follower: per plant step starting at t_p,
///   x <- model::step_rk4(model, x, tau_b(t_p), bias.sample(t_p), current, t_p, dt_p)
/// with the force bias seeded from the first split of setup.seed (as sim::run does), and the
/// thrust tau_b held over the step.
///
/// Thrust at plant time t: the command in force, i.e. the newest accepted command with
/// source_t <= t (the follower computed it for that instant, as sim::run applies the thrust of
/// control step k from t_k), saturated by setup.follower_thrust_limits when the scenario
/// enables them (disabled: applied unsaturated, as in sim::run), while it is fresh:
///   fresh at t  <=>  t - source_t <= command_timeout  and  t < source_t + valid_for
/// Otherwise stale: zero thrust, or, with a ramp-down time, the command's thrust scaled by
/// 1 - (t - t_stale) / ramp_down down to zero (t_stale: when it stopped being fresh), so a
/// lost link does not drop the thrust in one step (issue 5: "stale commands -> thrust ramps
/// down and an alarm"). Zero before the first command. The plant is integrated
/// up to a state tick only after the clock reached it, so only commands that had arrived by
/// then take part: one that arrives after the plant passed its source time applies from the
/// next plant step on. (Applying the newest arrival to every plant step since the last tick
/// instead would skip every other 100 Hz command at a 50 Hz tick and apply the rest up to a
/// tick early: enough phase error to turn t3.3's start into a full turn of the vessel.)
///
/// Acceptance (offer()), in this order: own MMSI, finite fields, validate(), the follower in
/// command (a command from another follower_id is refused while the newest accepted one is
/// still fresh at the arrival time), newer than the newest accepted by (source_time_ns,
/// sequence_number) lexicographically, and validity window not over at the arrival time.
class VesselTwin {
 public:
  /// @throws std::invalid_argument if plant_rate_hz is not finite and > 0, or
  /// command_timeout_ns <= 0.
  /// @param ramp_down_ns when commands go stale, the last one's thrust ramps linearly to zero
  ///        over this (scenario ns) instead of stopping at once; 0: zero at once.
  VesselTwin(const sim::SimulationSetup& setup, std::uint32_t mmsi, std::int64_t epoch_unix_ns,
             std::int64_t command_timeout_ns, std::int64_t ramp_down_ns = 0);

  /// Judges a command arriving at scenario time now_ns; an accepted one replaces the command
  /// in force.
  CommandVerdict offer(const ais::ThrustCommand& command, std::int64_t now_ns);

  /// The thrust the plant gets at scenario time t_ns.
  AppliedThrust thrust_at(std::int64_t t_ns) const;
  /// Whether the command in force is fresh at scenario time t_ns (see thrust_at).
  bool fresh_at(std::int64_t t_ns) const;

  /// Integrates whole plant steps up to the last one at or before t_s (>= time_s()).
  void advance_to(double t_s);
  /// The state at t_s >= time_s(): advance_to(t_s), then a partial step (bias without its
  /// noise, so the random stream stays on the plant grid) if t_s is between steps.
  model::VesselState state_at(double t_s);
  /// The state at t_s >= time_s() as state_at() would give it, without committing anything:
  /// whole plant steps with a copy of the bias stream, then the partial step. The process
  /// commits only up to a lag behind the clock (so a command that arrives a little late still
  /// acts from its source time) and publishes this for the tick.
  model::VesselState predict_state_at(double t_s) const;

  double time_s() const { return static_cast<double>(steps_) * dt_p_s_; }
  const model::VesselState& state() const { return state_; }
  double plant_step_s() const { return dt_p_s_; }
  const CommandCounts& counts() const { return counts_; }
  /// The newest accepted command, if any (it may not be in force yet: see thrust_at).
  const std::optional<ais::ThrustCommand>& command() const { return command_; }
  std::uint32_t mmsi() const { return mmsi_; }

 private:
  model::VesselModel model_;
  std::optional<model::ThrustLimits> limits_;
  model::OceanCurrent current_;
  model::SinusoidalSignal bias_signal_b_;
  model::ForceBias bias_;
  std::uint32_t mmsi_;
  std::int64_t epoch_unix_ns_;
  std::int64_t command_timeout_ns_;
  std::int64_t ramp_down_ns_;
  double dt_p_s_;
  std::int64_t steps_ = 0;
  model::VesselState state_;
  /// The command in force at scenario time t_ns (see the class comment), or null.
  const ais::ThrustCommand* command_in_force(std::int64_t t_ns) const;

  std::optional<ais::ThrustCommand> command_;
  /// Accepted commands by source time, from the one in force at the plant's time on.
  std::deque<ais::ThrustCommand> schedule_;
  CommandCounts counts_;
};

/// Who is in command (issue 9): the origin (the DDS writer's GUID, as the shell names it) of the
/// applied commands. A change is a new follower taking command (a handover after the first went
/// stale, or a writer that should not be there): the shell warns and audits it.
class CommandOrigin {
 public:
  /// An applied command from `origin`: the previous origin when this one differs from it; none
  /// for the first command and for the same origin.
  std::optional<std::string> on_applied(const std::string& origin);
  /// The origin of the newest applied command ("" before the first).
  const std::string& current() const { return current_; }
  /// Changes seen (not counting the first command).
  std::uint64_t changes() const { return changes_; }

 private:
  std::string current_;
  bool any_ = false;
  std::uint64_t changes_ = 0;
};

/// The own-ship fix of state x, as the leader's position_fix() (services/leader/leader_core.h:
/// position, SOG, COG, heading, ROT, UTC second in SI / NED of `frame`) plus the measured body
/// velocity [u, v] and r, both flagged valid. Navigation status: 0 (under way using engine)
/// while commands are fresh, 2 (not under command) while stale -- the stale-command alarm as
/// it shows on the wire (OwnShipState has no alarm field).
ais::OwnShipFix own_ship_fix(const model::VesselState& x, const ais::LocalNedFrame& frame,
                             std::uint32_t mmsi, std::uint64_t sequence_number,
                             std::int64_t source_time_ns, bool stale);

/// The vessel's identity in its static data.
using ShipIdentity = service::ShipIdentity;

/// The vessel's AIS message 5. Hull: Cybership II (vessel.h, the 1:70 supply-vessel model,
/// 1.255 m long) at full scale, 1.255 m * 70 = 87.85 m ~ 88 m; beam assumed 0.29 m * 70 =
/// 20.3 m ~ 20 m (the model's published beam, about 0.29 m, is not in vessel.h). GNSS antenna
/// (the point the plant moves) at midships on the centreline: to_bow 44, to_stern 44,
/// to_port 10, to_starboard 10 m. Ship type 90 (other type: an offshore supply vessel has no
/// own code), EPFD 1 (GPS), IMO, ETA, draught and destination n/a.
ais::StaticVoyageData static_voyage_data(const ShipIdentity& ship, std::uint64_t sequence_number,
                                         std::int64_t source_time_ns);

/// Below this speed over ground (m/s) the course is reported n/a.
inline constexpr double kCourseMinSpeedMps = service::kCourseMinSpeedMps;

}  // namespace alongside::vessel
