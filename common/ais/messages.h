#pragma once
// Plain mirrors of the DDS wire types of idl/alongside.idl, field for field, same names, same
// units, same 'not available' (n/a) sentinels, but with no DDS in sight: the estimator side
// and the tests use these, and only common/dds copies them to and from the generated types.
//
// PositionReport, StaticVoyageData and the position part of OwnShipState are in AIS units
// (ITU-R M.1371; /work/shared/spec/ais.md): degrees, knots, deg/min, compass angles clockwise
// from true north. Turn them into SI / NED with std::optional for n/a through decode() in
// common/ais/position_fix.h, after validate() in common/ais/validate.h. ThrustCommand,
// StationSetpoint and CoordinationStatus are SI already (their names carry the unit).

#include <cstdint>
#include <string>
#include <string_view>

namespace alongside::ais {

// ---- 'Not available' sentinels, AIS units (the same values as the IDL constants) ----------
inline constexpr double kSogNotAvailableKn = 102.3;         ///< raw 1023
inline constexpr double kSogMaxKn = 102.2;                  ///< raw 1022: "102.2 kn or more"
inline constexpr double kLongitudeNotAvailableDeg = 181.0;  ///< raw 0x6791AC0
inline constexpr double kLatitudeNotAvailableDeg = 91.0;    ///< raw 0x3412140
inline constexpr double kCogNotAvailableDeg = 360.0;        ///< raw 3600
inline constexpr double kHeadingNotAvailableDeg = 511.0;    ///< raw 511
/// AIS sends ROT_AIS = 4.733 sqrt(ROT deg/min), sign = direction, n/a = -128. As deg/min,
/// -128 is a real turn rate, so the deg/min sentinel is the image of raw -128:
/// -(128 / 4.733)^2 = -731.386 deg/min (rounded to 1e-3; matched within kRotSentinelTolDegPerMin).
inline constexpr double kRotNotAvailableDegPerMin = -731.386;
/// Largest turn rate AIS can express: raw +-127, (127 / 4.733)^2 = 720.003 deg/min.
inline constexpr double kRotMaxDegPerMin = (127.0 / 4.733) * (127.0 / 4.733);
inline constexpr std::uint8_t kNavigationStatusNotAvailable = 15;
inline constexpr std::uint8_t kUtcSecondNotAvailable = 60;  ///< 61 manual, 62 DR, 63 inoperative
inline constexpr std::uint8_t kManoeuvreNotAvailable = 0;   ///< 1 none, 2 special

/// A value within this of a sentinel reads as n/a, so decoders that compute 1023 * 0.1 =
/// 102.30000000000001 still produce n/a. COG only matches from above: [360, 360 + tol].
inline constexpr double kSentinelTol = 1e-9;
/// ROT's sentinel is rounded; -(128 / 4.733)^2 computed any way lands within this of it.
inline constexpr double kRotSentinelTolDegPerMin = 1e-3;

/// AIS class: A sends messages 1/2/3 and 5, B sends 18 and 24.
enum class AisClass : std::uint32_t { kA = 0, kB = 1 };

/// AIS messages 1/2/3 and 18, AIS units (see idl/alongside.idl for every field's range).
struct PositionReport {
  std::uint32_t mmsi = 0;  ///< 9 digits
  AisClass ais_class = AisClass::kA;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;                                 ///< ns since the Unix epoch, UTC
  std::uint8_t navigation_status = kNavigationStatusNotAvailable;  ///< 0-14; 15 n/a
  double rate_of_turn_deg_per_min = kRotNotAvailableDegPerMin;     ///< + = to starboard
  double sog_kn = kSogNotAvailableKn;                              ///< [0, 102.2]
  bool position_accuracy_high = false;                             ///< < 10 m (DGNSS)
  double longitude_deg = kLongitudeNotAvailableDeg;                ///< [-180, 180], east +
  double latitude_deg = kLatitudeNotAvailableDeg;                  ///< [-90, 90], north +
  double cog_deg = kCogNotAvailableDeg;                            ///< [0, 360) from north
  double true_heading_deg = kHeadingNotAvailableDeg;               ///< [0, 360) from north
  std::uint8_t utc_second = kUtcSecondNotAvailable;                ///< 0-59; 60-63 n/a
  std::uint8_t manoeuvre_indicator = kManoeuvreNotAvailable;       ///< 0 n/a, 1 none, 2 special
  bool raim = false;

  bool operator==(const PositionReport&) const = default;
};

/// AIS messages 5 and 24. Strings in the AIS six-bit set (ASCII 0x20-0x5F), '@' padding
/// stripped; 0 / empty means n/a where AIS says so.
struct StaticVoyageData {
  std::uint32_t mmsi = 0;
  AisClass ais_class = AisClass::kA;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  std::uint32_t imo = 0;            ///< 7 digits; 0 n/a
  std::string call_sign;            ///< <= 7 characters
  std::string name;                 ///< <= 20 characters
  std::uint8_t ship_type = 0;       ///< 0 n/a, 1-99
  std::uint16_t to_bow_m = 0;       ///< antenna to bow; 0 n/a; <= 511 (511: or more)
  std::uint16_t to_stern_m = 0;     ///< antenna to stern; 0 n/a; <= 511
  std::uint8_t to_port_m = 0;       ///< antenna to port side; 0 n/a; <= 63 (63: or more)
  std::uint8_t to_starboard_m = 0;  ///< antenna to starboard side; 0 n/a; <= 63
  std::uint8_t epfd_type = 0;       ///< 0 undefined, 1 GPS, ..., 15 internal GNSS
  std::uint8_t eta_month = 0;       ///< 1-12; 0 n/a
  std::uint8_t eta_day = 0;         ///< 1-31; 0 n/a
  std::uint8_t eta_hour = 24;       ///< 0-23; 24 n/a
  std::uint8_t eta_minute = 60;     ///< 0-59; 60 n/a
  double draught_m = 0.0;           ///< (0, 25.5]; 0 n/a
  std::string destination;          ///< <= 20 characters

  bool operator==(const StaticVoyageData&) const = default;
};

/// The supply vessel's own sensors: the position fields of PositionReport (same units and
/// sentinels) plus the body velocity nu_b = [u, v, r] (x forward, y starboard, z down), SI,
/// each part with its validity flag.
struct OwnShipState {
  PositionReport position;
  bool linear_velocity_valid = false;
  double surge_mps = 0.0;  ///< u
  double sway_mps = 0.0;   ///< v
  bool yaw_rate_valid = false;
  double yaw_rate_radps = 0.0;  ///< r, + = to starboard

  bool operator==(const OwnShipState&) const = default;
};

/// Follower -> vessel: tau_b = [X, Y, N] in the vessel's body frame (x forward, y starboard,
/// z down); apply until source_time_ns + valid_for_ns.
struct ThrustCommand {
  std::uint32_t vessel_mmsi = 0;
  std::uint32_t follower_id = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  std::int64_t valid_for_ns = 0;  ///< > 0
  /// Source time of the newest leader PositionReport the estimate had; 0: none.
  std::int64_t leader_report_time_ns = 0;
  /// Source time of the newest OwnShipState the step had; 0: none.
  std::int64_t own_state_time_ns = 0;
  /// StationSetpoint samples the follower had taken from its reader (any verdict) so far.
  std::uint64_t setpoints_taken = 0;
  double force_x_n = 0.0;    ///< X, N
  double force_y_n = 0.0;    ///< Y, N
  double moment_z_nm = 0.0;  ///< N, N m

  bool operator==(const ThrustCommand&) const = default;
};

enum class Scheme : std::uint32_t {
  kUnspecified = 0,
  kObserverController = 1,
  kVirtualVehicle = 2
};
enum class Feedback : std::uint32_t { kUnspecified = 0, kState = 1, kOutput = 2 };
/// coordination.md sec. 10.
enum class CoordinationMode : std::uint32_t {
  kUnspecified = 0,
  kWaiting = 1,       ///< no leader report or own state yet
  kCoordinating = 2,  ///< estimator corrected by fresh reports
  kPredicting = 3,    ///< report gap: predicting without correction
  kSafe = 4,          ///< staleness limit passed: declared safe mode, alarm
  kReentering = 5,    ///< reports back: smooth re-entry
};

/// What a StationSetpoint asks (issue 6: the console's operator commands).
enum class StationAction : std::uint32_t {
  kSetStation = 0,    ///< move to (d, gamma, alpha) through dynamic synchronization
  kSwitchScheme = 1,  ///< run `scheme` from now on (bumpless); the station fields are ignored
  kApproach = 2,      ///< glide in to the kept station (or to d, gamma, alpha if none is kept)
  kBreakAway = 3,     ///< glide out to the break-away distance; the station is kept
};

/// "set_station", "switch_scheme", "approach", "break_away": the action's name in logs and in
/// the console's commands (docs/console.md).
constexpr std::string_view station_action_name(StationAction a) {
  switch (a) {
    case StationAction::kSetStation:
      return "set_station";
    case StationAction::kSwitchScheme:
      return "switch_scheme";
    case StationAction::kApproach:
      return "approach";
    case StationAction::kBreakAway:
      return "break_away";
  }
  return "unknown";
}

/// "observer_controller", "virtual_vehicle"; "unspecified" for 0 and values out of range.
constexpr std::string_view scheme_name(Scheme s) {
  switch (s) {
    case Scheme::kObserverController:
      return "observer_controller";
    case Scheme::kVirtualVehicle:
      return "virtual_vehicle";
    case Scheme::kUnspecified:
      break;
  }
  return "unspecified";
}

/// "state", "output"; "unspecified" for 0 and values out of range.
constexpr std::string_view feedback_name(Feedback f) {
  switch (f) {
    case Feedback::kState:
      return "state";
    case Feedback::kOutput:
      return "output";
    case Feedback::kUnspecified:
      break;
  }
  return "unspecified";
}

/// The modes as the follower's logs, the monitor and the console name them: "waiting",
/// "coordinating", "coasting" (MODE_PREDICTING), "safe", "rejoining" (MODE_REENTERING);
/// "unspecified" for 0 and values out of range.
constexpr std::string_view coordination_mode_name(CoordinationMode m) {
  switch (m) {
    case CoordinationMode::kWaiting:
      return "waiting";
    case CoordinationMode::kCoordinating:
      return "coordinating";
    case CoordinationMode::kPredicting:
      return "coasting";
    case CoordinationMode::kSafe:
      return "safe";
    case CoordinationMode::kReentering:
      return "rejoining";
    case CoordinationMode::kUnspecified:
      break;
  }
  return "unspecified";
}

/// Operator -> follower. Reference vehicle (thesis Sec. 2.2.5, App. B):
///   x_r = x_m + R(psi_m) [d cos(gamma), d sin(gamma), 0],  psi_r = psi_m + alpha.
struct StationSetpoint {
  std::uint32_t vessel_mmsi = 0;
  std::uint32_t leader_mmsi = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  double distance_m = 0.0;          ///< d >= 0
  double bearing_rad = 0.0;         ///< gamma in [-pi, pi], + clockwise from the leader's bow
  double heading_offset_rad = 0.0;  ///< alpha in [-pi, pi]
  Scheme scheme = Scheme::kUnspecified;
  Feedback feedback = Feedback::kUnspecified;
  StationAction action = StationAction::kSetStation;

  bool operator==(const StationSetpoint&) const = default;
};

/// Follower -> everyone.
struct CoordinationStatus {
  std::uint32_t vessel_mmsi = 0;
  std::uint32_t follower_id = 0;
  std::uint32_t leader_mmsi = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  CoordinationMode mode = CoordinationMode::kUnspecified;
  Scheme scheme = Scheme::kUnspecified;
  Feedback feedback = Feedback::kUnspecified;
  double along_error_m = 0.0;                 ///< x - x_r along the leader's x (forward +)
  double across_error_m = 0.0;                ///< x - x_r along the leader's y (starboard +)
  double heading_error_rad = 0.0;             ///< psi - psi_r in [-pi, pi)
  double reference_distance_m = 0.0;          ///< d of the station in force, >= 0
  double reference_bearing_rad = 0.0;         ///< gamma, [-pi, pi]
  double reference_heading_offset_rad = 0.0;  ///< alpha, [-pi, pi]
  double leader_surge_mps = 0.0;              ///< estimated nu_m = [u, v, r]
  double leader_sway_mps = 0.0;
  double leader_yaw_rate_radps = 0.0;
  double report_age_s = 0.0;  ///< now - source time of the newest report used, >= 0
  double report_rate_hz = 0.0;
  std::uint64_t reports_received = 0;
  std::uint64_t reports_rejected = 0;
  std::uint64_t reports_lost = 0;
  /// The report reader's QoS events, counts since start (Fast DDS listener; periods are wall
  /// time): requested deadline missed, samples lost (on_sample_lost).
  std::uint64_t reports_deadline_missed = 0;
  std::uint64_t reports_dds_lost = 0;
  bool leader_alive = false;  ///< a report writer is alive (liveliness: alive_writers > 0)
  std::uint64_t own_states_received = 0;
  std::uint64_t own_states_rejected = 0;
  std::uint64_t own_states_lost = 0;
  std::uint64_t own_states_deadline_missed = 0;  ///< requested deadline missed, count
  std::uint64_t setpoints_applied = 0;
  std::uint64_t setpoints_refused = 0;   ///< valid, but the scheme refused it
  std::uint64_t setpoints_rejected = 0;  ///< dropped at the gate (invalid, order, leader)
  std::uint64_t commands_sent = 0;
  std::uint64_t commands_deadline_missed = 0;  ///< offered deadline missed, count
  bool saturated_x = false;
  bool saturated_y = false;
  bool saturated_z = false;
  double saturation_fraction = 0.0;  ///< [0, 1]
  /// The follower's estimate of the leader's pose at source_time_ns (WGS84); the three values
  /// are meaningful only when leader_estimate_valid (then 91 / 181 / 0 otherwise).
  bool leader_estimate_valid = false;
  double leader_estimate_latitude_deg = 91.0;    ///< [-90, 90]
  double leader_estimate_longitude_deg = 181.0;  ///< [-180, 180]
  double leader_estimate_heading_rad = 0.0;      ///< [0, 2 pi) from true north
  /// The station in force is the break-away station (SAFE policy or an operator's
  /// kBreakAway); the kept station returns at the next approach or rejoin.
  bool broken_away = false;
  /// Followers of one leader (issue 10): the nearest vessel of another pair with the same
  /// leader, from the follower's own-ship fixes; 0 / 0 with none.
  std::uint32_t nearest_follower_mmsi = 0;
  double nearest_follower_distance_m = 0.0;  ///< >= 0, m
  /// nearest_follower_distance_m is under the pairs file's min_separation_m.
  bool separation_alarm = false;
  /// The pair stopped on an error of its own (scheme failure, exception): no commands since.
  bool pair_failed = false;

  bool operator==(const CoordinationStatus&) const = default;
};

}  // namespace alongside::ais
