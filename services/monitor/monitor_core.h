#pragma once
// The logic of alongside-monitor, apart from its DDS shell (style.md "Math apart from
// middleware"): per-topic acceptance and counts (ais::validate, expected MMSIs, sequence gaps,
// bursts of invalid samples), the fleet picture (leader, vessel, follower, commands), the
// monitor's own formation measurement, the alarms, and the two renderings of a Snapshot (one
// JSON Lines object; the terminal summary). Eigen, ais, control and sim only; no DDS, no
// logging, no clock: every call takes the monitor's "now" (scenario time as ns since the Unix
// epoch, ScaledClock::now_unix_ns()) from the caller, and log lines come back as LogEvents.
//
// Formation measurement, independent of the follower's self-report (CoordinationStatus): for
// each accepted OwnShipState with position and heading, at its source time t,
//   x_m(t)  leader pose interpolated linearly between the two accepted leader reports that
//           bracket t (heading unwrapped between them); if t is after the newest report,
//           extrapolated from the two newest by at most one report period (newest - previous);
//           a state further ahead is held (up to kPendingStates) until the report that
//           brackets it arrives (a late leader report on a loaded host), then interpolated;
//           otherwise (older than the history, no leader report) skipped and counted
//   x_r     = x_m + R(psi_m) [d cos(gamma), d sin(gamma), 0],  psi_r = psi_m + alpha
//           (reference vehicle, thesis Sec. 2.2.5, App. B; control::reference_pose), with
//           (d, gamma, alpha) from the newest CoordinationStatus's reference_* fields, else the
//           scenario's `reference`
//   e_n     = x - x_r (NED: [N m, E m, psi rad])
//   [along, across] = R(psi_m)^T [e_N, e_E]   (leader body frame: x forward, y starboard, m)
//   heading = wrap_to_pi(e_psi) (rad, [-pi, pi)),  position error |e| = |[e_N, e_E]| (m)
// Statistics over the states with t >= epoch + steady_from_s: count, rms and max |e|,
// max |heading|.
//
// Separation (issue 5, no collision course): for the same states, the centre-to-centre
// distance |[N, E] - [N_m(t), E_m(t)]| (m) between the vessel and the leader pose x_m(t) above;
// its minimum over the whole run (every measured state, not only the steady window) and when it
// happened; the separation_low alarm while the newest one is under min_separation_m.
//
// Fleet (issue 6): PositionReport and StaticVoyageData from any MMSI other than the leader and
// the vessel are AIS traffic: counted per topic as `traffic` (not unexpected), kept in the
// fleet table with the leader and the vessel (one row per MMSI; the vessel's row also from its
// OwnShipState), bounded to max_vessels (the least recently heard dropped and counted) and
// expired after vessel_timeout_s unheard (monitor time). Link health rows per topic and stream
// (leader, vessel, follower id) and one per topic for all traffic; alarms with identity, hold
// and acknowledgement (alarm_book.h), CPA/TCPA between every pair of the fleet (cpa.h), the
// reference point x_r now, the follower's leader estimate and the newest thrust command.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <list>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/control/reference_vehicle.h"
#include "common/model/vessel.h"
#include "services/monitor/alarm_book.h"
#include "services/monitor/cpa.h"

namespace alongside::monitor {

/// The six topics, in the order of the JSON object and the display table.
enum class Topic : std::uint8_t {
  kPositionReport = 0,
  kStaticVoyageData,
  kOwnShipState,
  kThrustCommand,
  kCoordinationStatus,
  kStationSetpoint,
};
inline constexpr std::size_t kTopicCount = 6;
/// "position_report", "static_voyage_data", "own_ship_state", "thrust_command",
/// "coordination_status", "station_setpoint": the JSON keys.
std::string_view topic_key(Topic topic);
/// The topics whose reader profile has a liveliness lease (position_report, own_ship_state,
/// thrust_command): alive_writers means something only there.
bool has_liveliness(Topic topic);

/// Follower instances seen within this many scenario seconds count as present (second
/// follower alarm, commands.followers); so do unexpected MMSIs for their alarm.
inline constexpr double kPresenceWindowS = 5.0;
/// Leader reports kept for the interpolation.
inline constexpr std::size_t kLeaderHistory = 64;
/// Own-ship states newer than the newest leader report by more than one report period, held
/// for the report that brackets them (the oldest is skipped when full).
inline constexpr std::size_t kPendingStates = 256;
/// At most this many cpa alarms at a time (the closest pairs): a crowded anchorage must not
/// bury the formation's alarms.
inline constexpr std::size_t kMaxCpaAlarms = 100;
/// A speed over ground under this (m/s, about 0.1 kn) with the course n/a counts as still
/// for the CPA (AIS sends COG n/a for ships at rest).
inline constexpr double kStillSogMps = 0.05;

/// A hull's size, m (model scale for the formation ships).
struct HullSize {
  double length_m = 0.0;  ///< overall length, > 0
  double beam_m = 0.0;    ///< > 0
  bool operator==(const HullSize&) const = default;
};

/// What the monitor is configured with. All times are scenario time.
struct MonitorConfig {
  std::uint32_t leader_mmsi = 0;  ///< expected leader
  std::uint32_t vessel_mmsi = 0;  ///< expected supply vessel
  ais::GeoPoint origin;           ///< WGS84 point of the local NED origin (N = E = 0)
  /// The station until a CoordinationStatus says which one is in force.
  control::ReferenceOffset reference;
  std::int64_t epoch_unix_ns = 0;  ///< scenario t = 0, ns since the Unix epoch
  /// When the monitor started (Unix ns, scenario clock): a leader that has not reported
  /// stale_after_s after this raises report_gap.
  std::int64_t start_unix_ns = 0;
  double steady_from_s = 0.0;  ///< start of the formation statistics window, scenario s
  /// Leader report age that raises report_gap, s, > 0; also the stale threshold of the link
  /// rows (at least 3 report periods) and the freshness limit of thrust_saturated.
  double stale_after_s = 1.0;
  double period_s = 1.0;  ///< status period: window of rate_hz, latency and invalid_samples, s
  /// Centre-to-centre distance to the leader under which separation_low is raised, m, >= 0;
  /// 0: no alarm.
  double min_separation_m = 0.0;
  /// The vessel's actuator limits (a ThrustCommand at them counts as saturated).
  model::ThrustLimits thrust_limits;
  /// Hull sizes by MMSI (the formation ships at model scale); they win over AIS dimensions.
  std::map<std::uint32_t, HullSize> hulls;
  /// CPA under which a pair raises cpa, m, >= 0; 0: min_separation_m (and no CPA alarm if
  /// that is 0 too).
  double cpa_min_m = 0.0;
  double tcpa_max_s = 60.0;         ///< only CPAs within this are dangerous, s, > 0
  double saturation_alarm_s = 5.0;  ///< thrust saturated longer than this raises, s, >= 0
  double alarm_hold_s = 10.0;       ///< a condition back within this is the same alarm, s
  std::size_t max_vessels = 20000;  ///< fleet table bound, >= 2
  double vessel_timeout_s = 600.0;  ///< a vessel (or stream row) unheard this long is dropped
  double cpa_period_s = 1.0;        ///< the CPA search runs at most once per this, s, > 0

  /// cpa_min_m, or min_separation_m if that is 0.
  double effective_cpa_min_m() const { return cpa_min_m > 0.0 ? cpa_min_m : min_separation_m; }
};

/// Throws std::invalid_argument naming the field and value: MMSIs not 9 digits or equal,
/// non-finite or non-positive stale_after_s / period_s / tcpa_max_s / vessel_timeout_s /
/// cpa_period_s / thrust_limits.*, negative or non-finite steady_from_s, min_separation_m,
/// cpa_min_m, saturation_alarm_s or alarm_hold_s, max_vessels < 2, a hull with a bad MMSI or a
/// length or beam not in (0, 1000] m, a reference outside the scenario schema's ranges (d in
/// [0, 1e4] m, gamma and alpha in [-pi, pi] rad).
void check(const MonitorConfig& config);

/// A log line for the shell to emit.
enum class Severity : std::uint8_t { kInfo, kWarn, kError };
struct LogEvent {
  Severity severity = Severity::kInfo;
  std::string message;
  bool operator==(const LogEvent&) const = default;
};

/// An accepted leader report with position and heading, in the local NED plane.
struct LeaderSample {
  std::int64_t source_time_ns = 0;
  /// x_m = [N m, E m, psi rad], psi from the frame's north in [0, 2 pi).
  Eigen::Vector3d eta_n = Eigen::Vector3d::Zero();
};

/// x_m at time_ns from `history` (ascending source times, see the header comment):
/// interpolated between the bracketing pair, heading unwrapped between them (the result's
/// heading may leave [0, 2 pi)); a sample at exactly time_ns is returned as is; after the
/// newest, extrapolated from the two newest if time_ns - newest <= newest - previous;
/// std::nullopt otherwise.
std::optional<Eigen::Vector3d> leader_pose_at(const std::deque<LeaderSample>& history,
                                              std::int64_t time_ns);

/// x - x_r in the leader's body frame.
struct FormationError {
  double along_m = 0.0;           ///< forward +
  double across_m = 0.0;          ///< starboard +
  double heading_rad = 0.0;       ///< psi - psi_r wrapped to [-pi, pi)
  double position_error_m = 0.0;  ///< |[e_N, e_E]|
};
/// @param eta_n follower pose [N m, E m, psi rad]; @param eta_m_n leader pose, same frame.
FormationError formation_error(const Eigen::Vector3d& eta_n, const Eigen::Vector3d& eta_m_n,
                               const control::ReferenceOffset& offset);

// ---- Snapshot: everything a status line, the display and the console show -------------------

struct TopicStatus {
  std::uint64_t received = 0;         ///< every sample taken
  std::uint64_t accepted = 0;         ///< valid and from an expected MMSI
  std::uint64_t rejected = 0;         ///< failed ais::validate (dropped)
  std::uint64_t unexpected_mmsi = 0;  ///< valid but from / for an unexpected MMSI (dropped)
  std::uint64_t lost = 0;             ///< sequence numbers skipped, summed over the streams
  double rate_hz = 0.0;               ///< accepted per scenario s over the last period
  std::optional<double> age_s;        ///< now - newest accepted source time, s
  // The monitor's own reader's QoS events (Fast DDS listener counts, set by the shell with
  // MonitorCore::set_link_stats; periods are wall time):
  std::uint64_t dds_lost = 0;         ///< samples Fast DDS reported lost (on_sample_lost)
  std::uint64_t deadline_missed = 0;  ///< requested deadline missed (topics with a deadline)
  std::int32_t alive_writers = 0;     ///< matched writers alive now (liveliness)
  /// Valid AIS traffic (position_report, static_voyage_data from any other MMSI): into the
  /// fleet table, not `accepted`; received = accepted + rejected + unexpected_mmsi + traffic.
  std::uint64_t traffic = 0;
  std::uint64_t traffic_lost = 0;  ///< sequence gaps among the traffic, per MMSI, summed
};

/// What the shell's DDS reader of one topic counted (dds::LinkStats, without DDS).
struct LinkCounts {
  std::uint64_t dds_lost = 0;
  std::uint64_t deadline_missed = 0;
  std::int32_t alive_writers = 0;
};

struct ShipStatus {
  std::uint32_t mmsi = 0;
  std::optional<std::string> name;        ///< from StaticVoyageData; nullopt until seen or if empty
  std::optional<double> north_m, east_m;  ///< local NED; nullopt if the position was n/a
  std::optional<double> lat_deg, lon_deg;  ///< WGS84; nullopt if n/a
  std::optional<double> heading_rad;       ///< from the frame's north, [0, 2 pi); n/a: nullopt
  std::optional<double> cog_rad;           ///< course over ground, as heading_rad
  std::optional<double> sog_mps;
  double at_t_s = 0.0;  ///< the sample's source time, scenario s
  /// Vessel only: navigation status 2 (not under command), the vessel's stale-command flag.
  std::optional<bool> stale;
};

struct FollowerStatus {
  ais::CoordinationStatus status;  ///< the newest accepted CoordinationStatus
  double age_s = 0.0;              ///< now - its source time
};

struct FormationSample {
  FormationError error;
  /// Centre-to-centre distance vessel - leader (x_m(t)) in the horizontal plane, m.
  double separation_m = 0.0;
  double at_t_s = 0.0;  ///< the own-ship state's source time, scenario s
};

struct FormationStats {
  double since_t_s = 0.0;
  std::uint64_t samples = 0;
  /// Own-ship states (any time) with a pose for which no leader pose could be had.
  std::uint64_t skipped = 0;
  std::optional<double> rms_position_error_m;  ///< nullopt with no samples
  std::optional<double> max_position_error_m;
  std::optional<double> max_abs_heading_error_rad;
  /// Smallest separation over every measured state (the whole run, not only since since_t_s)
  /// and the source time of that state, scenario s; nullopt before the first.
  std::optional<double> min_separation_m;
  std::optional<double> min_separation_at_t_s;
};

struct LastCommand {
  std::uint32_t follower_id = 0;
  double force_x_n = 0.0, force_y_n = 0.0, moment_z_nm = 0.0;
  double age_s = 0.0;  ///< now - its source time
  /// Its source time - leader_report_time_ns (how old the leader report behind it was); nullopt
  /// when the follower had none (0).
  std::optional<double> leader_report_age_s;
};

struct CommandSummary {
  std::uint64_t received = 0;
  std::uint64_t accepted = 0;
  std::vector<std::uint32_t> followers;  ///< follower_ids of commands in the last 5 s, ascending
  std::optional<LastCommand> last;
};

/// The station x_r = control::reference_pose(x_m(now), reference in force): where the vessel
/// should be now. x_m(now) as for the formation measurement at `now`, else the newest report.
struct ReferencePoint {
  double north_m = 0.0, east_m = 0.0;
  double heading_rad = 0.0;  ///< [0, 2 pi)
};

/// The follower's estimate of the leader x_hat_m (CoordinationStatus), in the local NED frame.
struct LeaderEstimate {
  double north_m = 0.0, east_m = 0.0;
  double heading_rad = 0.0;  ///< [0, 2 pi), from the frame's north
  /// R(psi_hat) [u_hat, v_hat]: the estimated leader velocity over ground, NED, m/s.
  double velocity_north_mps = 0.0, velocity_east_mps = 0.0;
  double yaw_rate_radps = 0.0;
  double at_t_s = 0.0;  ///< the status's source time, scenario s
};

/// The newest ThrustCommand against the vessel's limits.
struct ThrustStatus {
  double force_x_n = 0.0, force_y_n = 0.0, moment_z_nm = 0.0;
  double age_s = 0.0;
  model::ThrustLimits limits;
};

/// Whose stream a link row is.
enum class LinkRole : std::uint8_t { kLeader, kVessel, kFollower, kTraffic };
std::string_view link_role_name(LinkRole role);  ///< "leader", "vessel", "follower", "traffic"

/// Link colour states, as the follower's modes: ok ~ coordinating, late ~ coasting (age over
/// 1.5 report periods), stale ~ safe (age over max(stale_after_s, 3 periods)), none: nothing yet.
enum class LinkState : std::uint8_t { kOk, kLate, kStale, kNone };
std::string_view link_state_name(LinkState state);  ///< "ok", "late", "stale", "none"

/// One link health row (docs/console.md `Link`).
struct LinkRow {
  Topic topic = Topic::kPositionReport;
  std::uint32_t key = 0;  ///< MMSI or follower id; 0: all traffic
  LinkRole role = LinkRole::kLeader;
  std::uint64_t received = 0;         ///< samples of this stream taken (valid, of this stream)
  std::uint64_t lost = 0;             ///< sequence gaps
  double loss_fraction = 0.0;         ///< lost / (received + lost); 0 with neither
  double rate_hz = 0.0;               ///< received per scenario s over the last period
  std::uint64_t deadline_missed = 0;  ///< the topic's reader (set_link_stats)
  std::optional<std::int32_t> alive_writers;  ///< the topic's reader; nullopt without a lease
  /// Mean of (monitor receive time - source time) over the last period, s; nullopt if none.
  std::optional<double> latency_s;
  std::optional<double> age_s;  ///< now - newest source time, s
  /// The report period estimated from the stream (mean interval between consecutive source
  /// times; per vessel for traffic), s; nullopt before two samples.
  std::optional<double> period_s;
  LinkState state = LinkState::kNone;
};

enum class FleetRole : std::uint8_t { kLeader, kVessel, kTraffic };
std::string_view fleet_role_name(FleetRole role);  ///< "leader", "vessel", "traffic"

/// One fleet table row (docs/console.md `fleet`); nullopt where AIS said 'not available' or
/// nothing was heard yet.
struct FleetVessel {
  std::uint32_t mmsi = 0;
  FleetRole role = FleetRole::kTraffic;
  std::optional<std::string> name;
  std::optional<std::uint8_t> ship_type;  ///< 1-99
  std::optional<double> lat_deg, lon_deg;
  std::optional<double> north_m, east_m;  ///< local NED, m
  std::optional<double> sog_mps;
  std::optional<double> cog_rad;      ///< from the frame's north, [0, 2 pi)
  std::optional<double> heading_rad;  ///< from the frame's north, [0, 2 pi)
  std::optional<double> at_t_s;       ///< source time of the newest position, scenario s
  std::optional<double> age_s;        ///< now - the newest source time (position or static)
  /// MonitorConfig::hulls, else to_bow + to_stern and to_port + to_starboard (nullopt if any is
  /// n/a).
  std::optional<double> length_m, beam_m;
  std::optional<std::uint8_t> nav_status;  ///< 0-14; 15 (n/a): nullopt
  ais::AisClass ais_class = ais::AisClass::kA;
};

struct Snapshot {
  double t_s = 0.0;  ///< the monitor's scenario time, s since the epoch
  std::int64_t unix_ns = 0;
  std::array<TopicStatus, kTopicCount> topics{};
  std::uint64_t rejected_total = 0;  ///< invalid + unexpected MMSI, all topics
  std::optional<ShipStatus> leader, vessel;
  std::optional<FollowerStatus> follower;
  std::optional<FormationSample> formation;
  FormationStats formation_stats;
  CommandSummary commands;
  control::ReferenceOffset reference;  ///< the station the formation is measured against
  /// Listed alarms: active, or cleared and unacknowledged (alarm_book.h), in AlarmKind order,
  /// then by subject. `active` tells which hold now.
  std::vector<Alarm> alarms;
  std::optional<ReferencePoint> reference_point;
  std::optional<LeaderEstimate> estimate;  ///< nullopt unless leader_estimate_valid
  std::optional<ThrustStatus> thrust;
  std::vector<LinkRow> links;   ///< by topic, then role (leader, vessel, follower, traffic), key
  std::size_t fleet_count = 0;  ///< rows in the fleet table now
  std::uint64_t fleet_dropped = 0;  ///< rows dropped for max_vessels, since start
  std::uint64_t fleet_expired = 0;  ///< rows expired after vessel_timeout_s, since start
  std::vector<FleetVessel> fleet;   ///< by MMSI; only with snapshot(now, true)
  CpaSearchStats cpa_stats;         ///< of the newest CPA search
};

// ---- the core -----------------------------------------------------------------------------

/// Takes every sample of the six topics. Rules per sample, in order:
///  1. ais::validate; a failure is `rejected` and dropped. The first of a burst (a run of
///     invalid samples on one topic) is logged (warn, naming topic, MMSI, sequence number and
///     the validator's field and value); the next valid sample of that topic ends the burst
///     (info "samples valid again", with the burst's length).
///  2. MMSIs: position_report and static_voyage_data from the leader or the vessel are
///     accepted, from any other MMSI they are traffic (rule 4); own_ship_state from the vessel;
///     thrust_command for the vessel; coordination_status and station_setpoint for the vessel
///     and naming the leader. Anything else on those four counts as `unexpected_mmsi` and is
///     dropped; the first sample of each unexpected MMSI is logged (warn), and the alarm stays
///     while that MMSI was heard within kPresenceWindowS.
///  3. Accepted: sequence gaps are counted as lost per stream (position_report,
///     static_voyage_data and own_ship_state by MMSI; thrust_command and coordination_status
///     by follower_id; station_setpoint by vessel MMSI); a smaller sequence number restarts
///     the stream (no loss counted). A ThrustCommand or CoordinationStatus from a follower_id
///     not heard within kPresenceWindowS while another one is logs an error (second follower).
///  4. Traffic: counted as `traffic`, its sequence gaps per MMSI as `traffic_lost`, and kept
///     in the fleet table (so are the leader's and the vessel's reports and the vessel's
///     OwnShipState): a row per MMSI, the newest position by source time; a new MMSI with the
///     table at max_vessels drops the least recently heard row (fleet_dropped); a row unheard
///     (monitor time) for vessel_timeout_s expires (fleet_expired).
/// Not thread-safe: the shell serialises calls.
class MonitorCore {
 public:
  /// Calls check(config) (throws std::invalid_argument) and builds the NED frame
  /// (ais::FrameOriginError for a bad origin).
  explicit MonitorCore(const MonitorConfig& config);
  // Movable, not copyable (the fleet table holds iterators into its own list).
  MonitorCore(const MonitorCore&) = delete;
  MonitorCore& operator=(const MonitorCore&) = delete;
  MonitorCore(MonitorCore&&) = default;
  MonitorCore& operator=(MonitorCore&&) = default;

  /// @param now_unix_ns the monitor's scenario clock when the sample was taken.
  std::vector<LogEvent> on_sample(const ais::PositionReport& report, std::int64_t now_unix_ns);
  std::vector<LogEvent> on_sample(const ais::StaticVoyageData& data, std::int64_t now_unix_ns);
  std::vector<LogEvent> on_sample(const ais::OwnShipState& state, std::int64_t now_unix_ns);
  std::vector<LogEvent> on_sample(const ais::ThrustCommand& command, std::int64_t now_unix_ns);
  std::vector<LogEvent> on_sample(const ais::CoordinationStatus& status, std::int64_t now_unix_ns);
  std::vector<LogEvent> on_sample(const ais::StationSetpoint& setpoint, std::int64_t now_unix_ns);

  /// The picture at now_unix_ns. Evaluates the alarm conditions and updates the alarm book
  /// (hence not const); runs the CPA search if cpa_period_s has passed since the last one.
  /// Cost: O(fleet) for the CPA tracks and, with_fleet, the rows (see cpa.h for the search).
  /// @param with_fleet fill Snapshot::fleet (the fleet event, once per second), else only
  ///   fleet_count.
  Snapshot snapshot(std::int64_t now_unix_ns, bool with_fleet = false);

  /// Acknowledges the listed alarm `id` (Alarm::id) at now_unix_ns: kAcked, kAlreadyAcked, or
  /// kUnknown for an id not listed (nor held, alarm_book.h).
  AckResult ack(std::string_view id, std::int64_t now_unix_ns) {
    return alarms_.ack(id, now_unix_ns);
  }

  /// The shell's DDS reader counts of topic t (copied into its TopicStatus by snapshot()).
  void set_link_stats(Topic t, const LinkCounts& counts) {
    link_[static_cast<std::size_t>(t)] = counts;
  }

  /// The offset the formation is measured against now.
  const control::ReferenceOffset& reference() const { return reference_; }
  const MonitorConfig& config() const { return config_; }
  const ais::LocalNedFrame& frame() const { return frame_; }

 private:
  struct TopicState {
    TopicStatus counts;
    std::optional<std::int64_t> newest_source_ns;
    std::deque<std::int64_t> accepted_at_ns;          ///< monitor time of recent acceptances
    std::deque<std::int64_t> invalid_at_ns;           ///< monitor time of recent invalid samples
    std::uint64_t burst = 0;                          ///< invalid samples in the current burst
    std::map<std::uint64_t, std::uint64_t> last_seq;  ///< stream key -> newest sequence number
  };
  /// A link row's running numbers.
  struct StreamKey {
    Topic topic;
    LinkRole role;
    std::uint32_t key;
    auto operator<=>(const StreamKey&) const = default;
  };
  struct Stream {
    std::uint64_t received = 0, lost = 0;
    std::optional<std::int64_t> newest_source_ns;
    std::int64_t heard_ns = 0;  ///< monitor time of the newest sample
    double period_s = 0.0;      ///< 0: unknown
    std::uint64_t intervals = 0;
    /// (monitor time, latency s) of the samples within the last period.
    std::deque<std::pair<std::int64_t, double>> window;
    double window_latency_sum_s = 0.0;
    bool placeholder = false;  ///< listed before anything is heard, never expired
  };
  /// A fleet table row and its bookkeeping.
  struct FleetEntry {
    FleetVessel row;
    std::int64_t heard_ns = 0;                              ///< monitor time of the newest sample
    std::optional<std::int64_t> position_ns;                ///< source time of the newest position
    std::optional<std::int64_t> newest_source_ns;           ///< of any sample
    std::optional<Eigen::Vector2d> velocity_n_mps;          ///< over ground, NED, for the CPA
    std::optional<std::uint64_t> seq_position, seq_static;  ///< traffic streams only
    std::list<std::uint32_t>::iterator lru;
  };
  /// Consecutive saturated samples of one source.
  struct SaturationRun {
    std::optional<std::int64_t> since_ns;  ///< source time of the run's first sample
    std::int64_t newest_ns = 0;
    bool seen = false;
    std::string axes;  ///< "x,y" of the newest sample
  };

  TopicState& state(Topic t) { return topics_[static_cast<std::size_t>(t)]; }
  /// Step 1: counts, burst logging. @return true if valid.
  bool gate_valid(Topic t, bool valid, std::uint32_t mmsi, std::uint64_t seq,
                  const std::string& error, std::int64_t now_ns, std::vector<LogEvent>& events);
  /// Step 2 failure: counts and logs an unexpected MMSI.
  void unexpected(Topic t, std::uint32_t mmsi, std::string_view field, std::int64_t now_ns,
                  std::vector<LogEvent>& events);
  /// Step 3: counts an accepted sample of stream `key` (and its link row).
  void accept(Topic t, LinkRole role, std::uint64_t key, std::uint64_t seq, std::int64_t source_ns,
              std::int64_t now_ns);
  /// A sample of a link row: received, lost (already counted by the caller), latency, period.
  void stream_sample(Stream& s, std::uint64_t lost, std::int64_t source_ns, std::int64_t now_ns,
                     std::optional<std::int64_t> previous_source_ns);
  /// A follower_id heard (status or command); logs a second follower.
  void follower_heard(std::uint32_t follower_id, std::int64_t now_ns, const char* topic,
                      std::vector<LogEvent>& events);
  void prune(std::int64_t now_ns);
  /// Measures one state; false if no leader pose could be had for its time.
  bool measure(std::int64_t state_time_ns, const Eigen::Vector3d& eta_n);
  FleetRole role_of(std::uint32_t mmsi) const;
  /// The row of `mmsi`, created (dropping the least recently heard at max_vessels) if new;
  /// marks it heard at now_ns.
  FleetEntry& touch(std::uint32_t mmsi, std::int64_t now_ns);
  void expire_fleet(std::int64_t now_ns);
  /// A position part (PositionReport, OwnShipState) into its fleet row, if not older.
  void fleet_position(FleetEntry& e, const ais::PositionReport& p, const ShipStatus& ship,
                      std::optional<Eigen::Vector2d> velocity_n_mps);
  void fleet_static(FleetEntry& e, const ais::StaticVoyageData& d);
  /// Rule 4 bookkeeping of one traffic sample; @return its fleet row.
  FleetEntry& traffic(Topic t, std::uint32_t mmsi, std::uint64_t seq, std::int64_t source_ns,
                      std::int64_t now_ns);
  /// The alarm conditions that hold at now_ns (invalid_detail: the invalid samples of the
  /// last period, "" if none).
  std::vector<AlarmCondition> conditions(std::int64_t now_ns, const std::string& invalid_detail);
  void run_cpa(std::int64_t now_ns);
  std::vector<LinkRow> link_rows(std::int64_t now_ns);

  MonitorConfig config_;
  ais::LocalNedFrame frame_;
  control::ReferenceOffset reference_;
  std::array<TopicState, kTopicCount> topics_{};
  std::array<LinkCounts, kTopicCount> link_{};
  std::deque<LeaderSample> leader_history_;
  std::deque<LeaderSample> pending_states_;  ///< own-ship poses waiting for a leader report
  std::uint64_t skipped_ = 0;
  std::optional<ShipStatus> leader_, vessel_;
  std::map<std::uint32_t, std::string> names_;  ///< MMSI -> name from StaticVoyageData
  std::optional<FollowerStatus> follower_;
  std::optional<FormationSample> formation_;
  std::uint64_t stat_samples_ = 0;
  double stat_sum_sq_m2_ = 0.0, stat_max_m_ = 0.0, stat_max_heading_rad_ = 0.0;
  std::optional<FormationSample> min_separation_;  ///< the state with the smallest separation
  std::optional<LastCommand> last_command_;
  std::int64_t last_command_source_ns_ = 0;
  std::optional<std::int64_t> last_command_report_ns_;
  std::optional<std::int64_t> leader_report_ns_;  ///< newest leader PositionReport source time
  std::map<std::uint32_t, std::int64_t> followers_heard_ns_;  ///< status or command
  std::map<std::uint32_t, std::int64_t> command_followers_ns_;
  std::set<std::uint32_t> unexpected_logged_;
  std::map<std::uint32_t, std::int64_t> unexpected_heard_ns_;
  // Link rows.
  std::map<StreamKey, Stream> streams_;
  // Fleet table: rows by MMSI, and MMSIs from least to most recently heard.
  std::unordered_map<std::uint32_t, FleetEntry> fleet_;
  std::list<std::uint32_t> fleet_lru_;
  std::uint64_t fleet_dropped_ = 0, fleet_expired_ = 0;
  // Alarm inputs beyond the snapshot's picture.
  SaturationRun status_saturation_, command_saturation_;
  std::optional<std::uint32_t> rejected_follower_;
  std::uint64_t rejected_baseline_ = 0;
  std::optional<std::int64_t> rejected_rose_ns_;
  std::uint64_t rejected_rise_ = 0;  ///< reports_rejected added in the newest rise
  std::optional<std::int64_t> cpa_evaluated_ns_;
  std::vector<CpaPair> cpa_pairs_;
  CpaSearchStats cpa_stats_;
  AlarmBook alarms_;
};

/// Logs alarm state changes, from one Snapshot::alarms to the next: warn "alarm raised
/// kind=... id=... severity=... detail=..." for a new occurrence, info "alarm cleared kind=...
/// id=...", info "alarm active again kind=... id=..." for one back within the hold (the same
/// alarm, not raised anew), info "alarm acknowledged kind=... id=... at_t_s=...". An alarm
/// that left the list was cleared and acknowledged (alarm_book.h): whichever of the two it had
/// not shown is logged then.
class AlarmLog {
 public:
  std::vector<LogEvent> update(const std::vector<Alarm>& listed);

 private:
  struct Seen {
    AlarmKind kind;
    double raised_t_s;
    bool active, acked, listed;
  };
  std::map<std::string, Seen> seen_;
  std::deque<std::string> gone_;  ///< ids that left the list, oldest first (bounded memory)
};

/// "status" every period, "final" at the end.
enum class LineType : std::uint8_t { kStatus, kFinal };

/// One JSON Lines object (no trailing newline); the schema is in services/monitor/main.cc and
/// docs/monitor.md.
std::string to_json_line(const Snapshot& s, LineType type);

/// The terminal summary, several lines ending in '\n'; errors in mm, angles in degrees (the
/// console edge). @param ansi highlight the alarms with ANSI colour.
std::string render_display(const Snapshot& s, bool ansi);

}  // namespace alongside::monitor
