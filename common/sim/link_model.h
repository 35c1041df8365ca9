#pragma once
// The measurement link of the offline twin (issue 5): the leader's reports at their own period,
// lost (Bernoulli or a Gilbert burst chain, blackouts), delayed and jittered, AIS-rounded, and
// accepted in source-time order as the follower's gate accepts them (services/follower,
// SampleGate: a report older than the newest accepted one is dropped). sim::run feeds the law
// the newest accepted report dead-reckoned by common/control/dead_reckoning.h, as the
// distributed follower does (docs/architecture.md, "The follower's control step").
// Eigen only; deterministic for a seed.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "common/control/dead_reckoning.h"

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
};

/// Counts of one run's leader reports (the summary's "link" block).
struct LinkCounts {
  long sent = 0;          ///< reports taken
  long lost = 0;          ///< by the loss model
  long blacked_out = 0;   ///< taken during a blackout
  long out_of_order = 0;  ///< arrived after a newer one: dropped
  long accepted = 0;      ///< reached the estimator
};

/// Rounds x to the nearest multiple of quantum (quantum 0: x).
double quantize(double x, double quantum);

/// What a leader report says: its pose (position and heading rounded), the velocity over
/// ground from the rounded SOG and COG (none if the speed is under 1e-4 m/s, where AIS has no
/// course, zero if SOG rounds to 0) and the rate of turn r.
control::PoseSample leader_report(std::int64_t source_time_ns, const Eigen::Vector3d& eta_n,
                                  const Eigen::Vector2d& ground_velocity_n,
                                  double rate_of_turn_radps, const LinkModel& link);

/// The leader-report channel: send() the report of a report step, deliver() at every control
/// step.
class ReportChannel {
 public:
  /// @param report_period_s effective period (> 0), for the burst chain.
  /// @param seed the channel's own random stream.
  ReportChannel(const LinkModel& link, double report_period_s, std::uint64_t seed);

  /// Takes a report: lost, blacked out, or queued to arrive at source + delay + jitter.
  void send(const control::PoseSample& report);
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
