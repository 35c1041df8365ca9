#pragma once
// alongside-report's analysis (issue 8): a recorded voyage (record::Voyage) -> per run and per
// phase the figures of the thesis's Table 3.4 (mean and max |along|, |across|, |heading|
// error), settling time, thrust use and saturation, and link figures. No I/O, no logging, no
// DDS: report_render.h turns a Report into markdown, JSON and plots; main.cc reads the log.
// Spec: /work/shared/spec/coordination.md sec. 8 (Table 3.4: mean and max |error| per run) and
// sec. 10 (the modes on a lossy link: coordinating, predicting, safe, re-entering).
//
// Time. Every time is a sample's own source time (the fleet's scenario clock, which every
// process of a fleet shares), in s from the voyage's t0: the fleet's epoch_unix_ns (metadata
// "alongside.fleet") when the log has it, else the earliest source time in the log. A sample
// with source time 0 is placed at its log (receive) time instead. Receive times are used only
// for the latency figure (log time - source time of the leader's reports).
//
// Runs. One run per follower: CoordinationStatus samples of one (vessel_mmsi, follower_id), in
// source-time order; a sequence number that does not grow (a restarted follower) starts a new
// run. The run spans [t of its first status, t of its last status + the median status
// interval). ThrustCommands of the same (vessel_mmsi, follower_id) belong to the run whose span
// holds their time; the leader is the status's leader_mmsi (the first one; a change is noted).
//
// Phases (the rules; each phase is a half-open interval [start_s, end_s) that starts at a
// status sample; together they cover the run):
//   1. Segments. The run is cut at its first status, at every status whose broken_away differs
//      from the one before, and at every operator APPROACH or SET_STATION (a StationSetpoint
//      to the run's vessel) that the follower applied: the cut is the first status after the
//      setpoint whose setpoints_applied exceeds the count before it (and comes before the next
//      setpoint to that vessel); a setpoint never applied (refused or rejected) cuts nothing.
//   2. A segment whose statuses are broken_away is a "breakaway" phase (the glide out and the
//      time held out, by the operator's BREAK_AWAY, the SAFE policy or --start-standby).
//   3. Any other segment is an "approach" until the position error |e| = hypot(along, across)
//      enters the settle band (|e| <= settle_band_m, and |heading error| <=
//      settle_heading_band_rad unless that is 0) and stays inside it for settle_hold_s, or
//      until the next cut if that comes sooner (settle_hold_s = 0: until the segment ends, the
//      classic settling time; at the run's end the whole hold is needed); the rest of the
//      segment is "alongside". The settling time is the time from the segment's start to that
//      entry; an approach that never settles has none and lasts its whole segment. An approach
//      already inside the band at its start is empty (settling time 0) and not listed.
//   4. Adjacent alongside phases, and adjacent breakaway phases, are merged (approaches are
//      not: each keeps its own settling time).
// The errors are the follower's own (CoordinationStatus: x - x_r in the leader's frame, x_r
// the reference in force, which glides during an approach or a break-away).
//
// Per phase (samples whose time is in [start_s, end_s)):
//   errors     mean and max |along_error_m|, |across_error_m|, |heading_error_rad|, |e|, over the
//              status samples (the follower publishes its status at a fixed rate, so the sample
//              mean is the time mean).
//   thrust     over the ThrustCommands: mean and max |X|, |Y|, |N|, and the impulse
//              sum |F_i| h_i with h_i = min(t_{i+1} - t_i, valid_for_i, end_s - t_i) (t_{i+1}
//              the run's next command): N s, N s, N m s.
//   saturation mean saturation_fraction, share of samples with saturated_x / _y / _z.
//   modes      time per CoordinationMode: status i holds until status i + 1 (the last until
//              the run's end); shares of the phase's duration.
//   counters   the follower's counters (cumulative in the status) as increments over the phase:
//              last value in the phase minus the last value before it (0 for the run's first).
//   link       the leader's PositionReports in the recorded log (the recorder's view; the
//              follower's own view is in counters): see LinkStats.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/ais/messages.h"
#include "common/record/voyage.h"

namespace alongside::report {

/// Caller error: an option out of range, naming it and its value.
class OptionError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct ReportOptions {
  /// Report only the runs of this vessel; none: every follower of the log.
  std::optional<std::uint32_t> vessel_mmsi;
  /// The leader when the log has no status to name it (for the track roles and the voyage's
  /// link section); none: the status's leader_mmsi.
  std::optional<std::uint32_t> leader_mmsi;
  /// Settle band on the position error |e| = hypot(along, across), m, > 0.
  double settle_band_m = 0.5;
  /// Settle band on |heading_error_rad| as well, rad, >= 0 (0: none, the position alone).
  double settle_heading_band_rad = 5.0 * 3.14159265358979323846 / 180.0;
  /// How long |e| must stay inside the band to count as settled, s, >= 0 (0: to the end of the
  /// segment).
  double settle_hold_s = 10.0;
  /// A gap is an interval between received leader reports longer than gap_intervals nominal
  /// report intervals, > 1.
  double gap_intervals = 3.0;
  /// The leader's nominal report interval, s, > 0; none: the median interval between reports
  /// of consecutive sequence numbers.
  std::optional<double> report_interval_s;
  /// @throws OptionError naming the option if one is out of range.
  void validate() const;
};

inline constexpr std::size_t kModeCount = 6;  ///< CoordinationMode values 0..5
/// The modes in report order (WAITING, COORDINATING, PREDICTING, SAFE, REENTERING, UNSPECIFIED).
const std::array<ais::CoordinationMode, kModeCount>& report_modes();

enum class PhaseKind { kApproach, kAlongside, kBreakaway };
/// "approach", "alongside", "breakaway".
std::string_view phase_name(PhaseKind k);

/// Table 3.4 form: mean and max absolute error over the status samples.
struct ErrorStats {
  std::size_t samples = 0;
  double mean_abs_along_m = 0.0, max_abs_along_m = 0.0;
  double mean_abs_across_m = 0.0, max_abs_across_m = 0.0;
  double mean_abs_heading_rad = 0.0, max_abs_heading_rad = 0.0;
  double mean_position_m = 0.0, max_position_m = 0.0;  ///< |e| = hypot(along, across)
};

/// Body-frame thrust tau_b = [X, Y, N] of the ThrustCommands.
struct ThrustStats {
  std::size_t commands = 0;
  double mean_abs_x_n = 0.0, mean_abs_y_n = 0.0, mean_abs_n_nm = 0.0;
  double max_abs_x_n = 0.0, max_abs_y_n = 0.0, max_abs_n_nm = 0.0;
  double impulse_x_ns = 0.0, impulse_y_ns = 0.0, impulse_n_nms = 0.0;  ///< sum |F| h
};

struct SaturationStats {
  std::size_t samples = 0;
  double mean_fraction = 0.0;                          ///< mean of saturation_fraction, [0, 1]
  double share_x = 0.0, share_y = 0.0, share_z = 0.0;  ///< share of samples saturated_*
};

/// The leader's PositionReports in a window, as recorded.
///   lost: sequence numbers missing between consecutive received reports (source-time order;
///         the loss is counted at the report after the hole); a sequence number that falls
///         (the leader restarted) counts as a restart, not a loss.
///   duplicates: reports received again (same sequence number and source time).
///   gaps: the intervals between consecutive received reports, and from the window's start to
///         the first and from the last to the window's end (a window with no report is one gap);
///         longest_gap_s the longest, gaps_over the count longer than gap_intervals nominal
///         intervals (none counted when no nominal interval is known).
struct LinkStats {
  std::size_t received = 0;
  std::uint64_t lost = 0;
  std::size_t duplicates = 0;
  std::size_t restarts = 0;
  double longest_gap_s = 0.0;
  std::size_t gaps_over = 0;
  std::optional<double> mean_latency_s, max_latency_s;  ///< log time - source time
};

/// Increments of the follower's cumulative CoordinationStatus counters.
struct FollowerCounters {
  std::uint64_t reports_received = 0, reports_rejected = 0, reports_lost = 0;
  std::uint64_t reports_deadline_missed = 0, reports_dds_lost = 0;
  std::uint64_t own_states_deadline_missed = 0, commands_deadline_missed = 0;
  std::uint64_t setpoints_applied = 0, setpoints_refused = 0, setpoints_rejected = 0;
};

/// Time in each CoordinationMode, s, indexed by the enum's value.
struct ModeTimes {
  std::array<double, kModeCount> duration_s{};
  double total_s() const;
  /// Share of the total, [0, 1]; 0 when the total is 0.
  double share(ais::CoordinationMode m) const;
};

/// The figures of one window of a run (a phase, or the whole run).
struct WindowStats {
  double start_s = 0.0, end_s = 0.0;
  /// Time covered, s: end_s - start_s; for a combination of windows (Run::by_kind) their sum.
  double covered_s = 0.0;
  double duration_s() const { return covered_s; }
  ErrorStats errors;
  ThrustStats thrust;
  SaturationStats saturation;
  ModeTimes modes;
  FollowerCounters counters;
  LinkStats link;
};

struct Phase {
  PhaseKind kind = PhaseKind::kApproach;
  int number = 1;  ///< 1-based count of this kind in the run
  WindowStats stats;
  /// Approach only: time from its start to entering the band for good; none: never settled.
  std::optional<double> settling_time_s;
};

/// A status sample, for the plots.
struct StatusPoint {
  double t_s = 0.0;
  double along_m = 0.0, across_m = 0.0, heading_rad = 0.0, position_m = 0.0;
  ais::CoordinationMode mode = ais::CoordinationMode::kUnspecified;
  bool broken_away = false;
};
/// A ThrustCommand, for the plots.
struct CommandPoint {
  double t_s = 0.0;
  double x_n = 0.0, y_n = 0.0, n_nm = 0.0;
};

struct Run {
  int number = 1;  ///< 1-based, in the order of the runs' start
  std::uint32_t vessel_mmsi = 0, follower_id = 0, leader_mmsi = 0;
  std::uint64_t first_sequence = 0, last_sequence = 0;
  ais::Scheme scheme = ais::Scheme::kUnspecified;  ///< of the first status
  ais::Feedback feedback = ais::Feedback::kUnspecified;
  WindowStats whole;  ///< the run as one window
  std::vector<Phase> phases;
  /// Every phase of one kind combined (the "per phase" figures of the thesis's Table 3.4 form:
  /// e.g. all alongside time of the run), for each kind the run has, in PhaseKind order:
  /// sample-weighted means, maxima of the maxima, sums of counts, impulses, mode and covered
  /// times; start_s / end_s of the first and last phase.
  std::vector<std::pair<PhaseKind, WindowStats>> by_kind;
  /// Settling time of the run's first approach; none: it never settled (or none started).
  std::optional<double> settling_time_s;
  std::vector<StatusPoint> statuses;
  std::vector<CommandPoint> commands;
  /// Source times of the leader's reports in the run's span (duplicates left out), s.
  std::vector<double> leader_report_t_s;
  /// The leader's nominal report interval used for the gaps, s; none: unknown.
  std::optional<double> leader_nominal_interval_s;
  std::vector<std::string> notes;
};

struct TrackPoint {
  double t_s = 0.0;
  double north_m = 0.0, east_m = 0.0;  ///< local NED plane about Report::origin
};
struct Track {
  std::uint32_t mmsi = 0;
  std::string role;    ///< "leader", "vessel" or "traffic"
  std::string source;  ///< "PositionReport" or "OwnShipState"
  std::vector<TrackPoint> points;
};

/// The link of one reporting MMSI over its whole stretch of the log ([first, last] report).
struct MmsiLink {
  std::uint32_t mmsi = 0;
  std::string role;
  std::optional<double> nominal_interval_s;
  LinkStats link;
};

struct Report {
  std::string log_path;  ///< set by the caller
  std::int64_t t0_unix_ns = 0;
  std::string t0_source;                       ///< "fleet epoch_unix_ns" or "first sample"
  double duration_s = 0.0;                     ///< t of the last sample
  std::map<std::string, std::size_t> samples;  ///< per topic
  std::map<std::string, std::string> fleet;
  /// The local NED plane's origin (WGS84, deg) and where it came from ("fleet metadata",
  /// "first leader report", "first report"); none: no position in the log.
  std::optional<double> origin_lat_deg, origin_lon_deg;
  std::string origin_source;
  ReportOptions options;
  std::optional<double> leader_nominal_interval_s;
  std::vector<Run> runs;
  /// Why there are no runs (no CoordinationStatus, or none of --vessel-mmsi); empty otherwise.
  std::string no_runs_reason;
  std::vector<MmsiLink> links;
  std::vector<Track> tracks;
  std::vector<std::string> log_notes;  ///< Voyage::notes, what the reader could not use
  std::vector<std::string> notes;      ///< the analysis's own
};

/// `a` and `b` as one window (see Run::by_kind).
WindowStats combine(const WindowStats& a, const WindowStats& b);

/// Analyses `voyage` (see the file comment for every rule).
/// @throws OptionError if `options` is out of range.
Report analyse(const record::Voyage& voyage, const ReportOptions& options);

}  // namespace alongside::report
