#pragma once
// The measurement link of the offline twin (issue 5): the leader's reports at their own period,
// lost (Bernoulli or a Gilbert burst chain, blackouts), delayed and jittered, AIS-rounded, and
// accepted in source-time order as the follower's gate accepts them (services/follower,
// SampleGate: a report older than the newest accepted one is dropped). sim::run feeds the law
// the newest accepted report dead-reckoned by common/control/dead_reckoning.h, as the
// distributed follower does (docs/architecture.md, "The follower's control step").
// With `ais` (AisReporting) the leader reports at the ITU-R M.1371 class A intervals for its
// speed and turn, every report rounded by the AIS codec (nmea::quantize) on a trip through
// WGS84 (ais::LocalNedFrame, ais::encode / decode: the one AIS <-> SI place), and stamped
// stamped with its arrival or with the fix time its UTC second gives
// (AisReportingModel::time_stamp). Deterministic for a seed.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/ais/position_fix.h"
#include "common/control/dead_reckoning.h"

namespace alongside::ais {
class LocalNedFrame;
}  // namespace alongside::ais

namespace alongside::sim {

/// What a control step does between samples (follower::BetweenSamples).
enum class BetweenSamples {
  /// The newest leader report dead-reckoned to the step's time (control::
  /// extrapolated_leader_pose), the own fix on its velocity (control::own_pose_at).
  kExtrapolate,
  /// A leader report at the step it arrives only (zero innovation at the others); the own fix
  /// held.
  kHold,
};

/// No leader report taken in [start_s, start_s + duration_s) gets through.
struct Blackout {
  double start_s = 0.0;
  double duration_s = 0.0;
};

/// AIS class A reporting of the leader (scenario.proto, message AisReporting).
struct AisReportingModel {
  /// ITU-R M.1371 class A intervals from the leader's SOG and turn; false: report_period_s.
  bool class_a_intervals = true;
  /// Every report through nmea::quantize (AIS resolution of every field).
  bool quantize = true;
  /// "Changing course": |rate of turn| above this, rad/s (default 5 deg / 30 s).
  double changing_course_rate_radps = 5.0 * 3.14159265358979323846 / 180.0 / 30.0;
  /// The report's values are those of the leader's 1 Hz GNSS fix at the latest whole second
  /// before the transmission (LeaderReporter); false: the state at the transmission.
  bool fix_on_utc_second = true;
  /// The time the receiver stamps a report with (scenario.proto, AisTimeStamp).
  enum class TimeStamp {
    kArrival,    ///< its arrival time
    kUtcSecond,  ///< the fix time from its UTC second and the arrival (nmea::ais_fix_time_ns)
    kSource,     ///< its true source time (an oracle)
  };
  TimeStamp time_stamp = TimeStamp::kUtcSecond;
  /// Fixed report period when !class_a_intervals, s (0: every control step).
  double report_period_s = 0.0;
  /// Origin of the local NED plane, WGS84 degrees.
  ais::GeoPoint origin{60.0, 5.0};
};

/// ITU-R M.1371 class A reporting interval of a ship under way (/work/shared/spec/ais.md,
/// "Reporting intervals"), s:
///   SOG <= 14 kn: 10 s, or 3 1/3 s while changing course
///   14 kn < SOG <= 23 kn: 6 s, or 2 s while changing course
///   SOG > 23 kn: 2 s
/// "Changing course": |rate_of_turn_radps| > changing_course_rate_radps.
/// @param sog_mps speed over ground, m/s (>= 0).
double class_a_report_interval_s(double sog_mps, double rate_of_turn_radps,
                                 double changing_course_rate_radps);

/// The link (common/config/scenario.proto, message Link, documents every field). Periods are
/// multiples of the control period; 0 means every control step.
struct LinkModel {
  double report_period_s = 0.0;
  double own_state_period_s = 0.0;
  /// Long-run share of reports lost, [0, 1]; mean_burst_s 0: independent losses, > 0: a
  /// Gilbert chain per report with P(bad->good) = T / mean_burst_s and
  /// P(good->bad) = rate / (1 - rate) P(bad->good).
  double loss_rate = 0.0;
  double mean_burst_s = 0.0;
  /// Arrival = source time + delay_s + U[0, jitter_s].
  double delay_s = 0.0;
  double jitter_s = 0.0;
  /// Rounding quanta of what a report says (0: exact): north and east (m), heading and course
  /// (rad), speed over ground (m/s).
  double position_quantum_m = 0.0;
  double heading_quantum_rad = 0.0;
  double speed_quantum_mps = 0.0;
  std::vector<Blackout> blackouts;
  BetweenSamples between_samples = BetweenSamples::kExtrapolate;
  /// With kExtrapolate: a newer report is brought in over this time, s (control::ReportBlend;
  /// 0: at once).
  double report_blend_s = 0.0;
  /// Present: AIS reporting of the leader instead of report_period_s and the quanta above.
  std::optional<AisReportingModel> ais;
};

/// Counts of one run's leader reports (the summary's "link" block).
struct LinkCounts {
  long sent = 0;          ///< reports taken
  long lost = 0;          ///< by the loss model
  long blacked_out = 0;   ///< taken during a blackout
  long out_of_order = 0;  ///< arrived after a newer one: dropped
  long accepted = 0;      ///< reached the estimator
  /// Source times of the reports taken, s (in order; for the tests of the AIS intervals).
  std::vector<double> sent_times_s;
  /// Largest age of the newest accepted report at a control step, s (now - its source time
  /// as the follower has it: the arrival with an AIS link that stamps arrival), and the time
  /// the age exceeded control::kDeadReckonHorizonS (10 s, the follower's default staleness
  /// limit, services/follower kSafeAfterS: there the follower would be in SAFE), s. From the
  /// first accepted report on.
  double max_report_age_s = 0.0;
  double stale_s = 0.0;
};

/// Rounds x to the nearest multiple of quantum (quantum 0: x).
double quantize(double x, double quantum);

/// What a leader report says: its pose (position and heading rounded), the velocity over
/// ground from the rounded SOG and COG (none if the speed is under 1e-4 m/s, where AIS has no
/// course, zero if SOG rounds to 0) and the rate of turn r.
control::PoseSample leader_report(std::int64_t source_time_ns, const Eigen::Vector3d& eta_n,
                                  const Eigen::Vector2d& ground_velocity_n,
                                  double rate_of_turn_radps, const LinkModel& link);

/// What an AIS class A position report of the leader says after a trip through the AIS codec:
/// eta_n and the velocity over ground to WGS84 about `frame`'s origin (position, true heading,
/// COG from true north at the ship, SOG, ROT), ais::encode, nmea::quantize (when `quantize`),
/// ais::decode, and back to the frame. The heading comes back unwrapped next to eta_n's (so
/// a report is continuous with the exact one); no ground velocity below 1e-4 m/s (AIS has no
/// course then), zero if SOG rounds to 0. Without `quantize` the report is exact.
/// @throws std::invalid_argument naming the field if the codec rejects a value (a pose off
///         the Earth, a non-finite value).
/// @param utc_second if given, set to the decoded report's UTC second (0-59, of
///        source_time_ns; ais::kUtcSecondNotAvailable if the report has none).
control::PoseSample ais_leader_report(std::int64_t source_time_ns, const Eigen::Vector3d& eta_n,
                                      const Eigen::Vector2d& ground_velocity_n,
                                      double rate_of_turn_radps, const ais::LocalNedFrame& frame,
                                      bool quantize, std::uint8_t* utc_second = nullptr);

/// A report as the leader transmits it: its values (sample.source_time_ns: when they were
/// true, the fix time), when it goes out, and the UTC second it says (AIS only).
struct LeaderTransmission {
  control::PoseSample sample;
  std::int64_t transmit_ns = 0;
  std::optional<std::uint8_t> utc_second;
};

/// When the leader reports and what it says: every report_period_s (a multiple of the control
/// period) with leader_report(), or, with an AIS link, at the class A interval for the SOG
/// and rate of turn of the step (a report is due at the control step nearest to the previous
/// report's due time plus the interval in force; when the interval shrinks below the time
/// already passed, at once) with ais_leader_report(). With AIS and fix_on_utc_second the
/// report's values are those of the leader's 1 Hz GNSS fix: the state at the control step at
/// (or first after) each whole second, and a report takes the latest fix older than its
/// transmission (at the very first step, the fix of that step), so on a 0.05 s grid a report
/// sent on a whole second carries the previous second's fix (1 s old) and one sent at
/// 3.35 s the fix of 3 s (0.35 s old). Fix times are whole seconds when the control period
/// divides 1 s (otherwise the step's time, up to a control period after the second).
class LeaderReporter {
 public:
  /// @param control_period_s the simulator's control period (> 0).
  LeaderReporter(const LinkModel& link, double control_period_s);
  ~LeaderReporter();
  LeaderReporter(const LeaderReporter&) = delete;
  LeaderReporter& operator=(const LeaderReporter&) = delete;

  /// Control step k (t = k T, now_ns its time; the leader's true state then): the report
  /// transmitted now, if one is due. Call at every control step (the fixes are taken here).
  std::optional<LeaderTransmission> at_step(long k, std::int64_t now_ns,
                                            const Eigen::Vector3d& eta_n,
                                            const Eigen::Vector2d& ground_velocity_n,
                                            double rate_of_turn_radps);
  /// The period the loss chain steps at, s: report_period_s, or 10 s (class A at <= 14 kn).
  double nominal_period_s() const { return nominal_period_s_; }

 private:
  const LinkModel& link_;
  double dt_s_;
  long every_ = 1;  // fixed period, in control steps
  double nominal_period_s_;
  std::optional<double> last_due_s_;  // class A: the due time of the previous report
  std::unique_ptr<ais::LocalNedFrame> frame_;
  struct Fix {
    std::int64_t time_ns;
    Eigen::Vector3d eta_n;
    Eigen::Vector2d ground_velocity_n;
    double rate_of_turn_radps;
  };
  std::optional<Fix> fix_, previous_fix_;  // the latest 1 Hz fix and the one before
};

/// The leader-report channel: send() the report of a report step, deliver() at every control
/// step.
class ReportChannel {
 public:
  /// @param report_period_s effective period (> 0), for the burst chain.
  /// @param seed the channel's own random stream.
  ReportChannel(const LinkModel& link, double report_period_s, std::uint64_t seed);

  /// Takes a report: lost, blacked out, or queued to arrive at source + delay + jitter.
  void send(const control::PoseSample& report);
  /// Takes a report transmitted at sent.transmit_ns (blackouts and sent_times_s on that time):
  /// lost, blacked out, or queued to arrive at transmit + delay + jitter, stamped as the AIS
  /// link's time_stamp says (without an AIS link: its source time).
  void send(const LeaderTransmission& sent);
  /// Accepts the queued reports that have arrived by now_ns, in arrival order, each only if it
  /// is newer (source time) than the newest accepted. @return whether one was accepted.
  bool deliver(std::int64_t now_ns);

  const std::optional<control::PoseSample>& newest() const { return newest_; }
  const std::optional<control::PoseSample>& previous() const { return previous_; }
  const LinkCounts& counts() const { return counts_; }

 private:
  struct InFlight {
    std::int64_t arrival_ns;
    long order;
    control::PoseSample report;
  };
  double uniform();  ///< [0, 1)
  bool lose();

  const LinkModel& link_;
  std::uint64_t rng_;
  double p_good_to_bad_ = 0.0, p_bad_to_good_ = 1.0;
  bool bad_ = false;
  std::vector<InFlight> in_flight_;
  std::optional<control::PoseSample> newest_, previous_;
  LinkCounts counts_;
};

}  // namespace alongside::sim
