#pragma once
// Named parameter studies as data: each case is a list of `--set path=value` overrides
// (common/config/scenario_loader.h) applied on top of a scenario, shared by the scenario tests
// and `alongside-sim --study`.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "common/sim/simulation.h"

namespace alongside::sim {

/// One case of a study: a name (an identifier, used in file names and tables), a one-line
/// description, and the overrides that turn a scenario into the case.
struct StudyCase {
  std::string name;
  std::string description;
  std::vector<std::string> overrides;
};

/// The robustness cases of thesis Sec. 5.3 (docs/models.md, "Plant integration and
/// disturbances"), in this order:
///   ideal          no disturbance (the scenario as it is)
///   model_errors   control model with parameters +50 % and linear damping only
///   current        ocean current (5.6), v_c = -[0, 0.2, 0] - [0.1, 0.1, 0.1] sin(0.1 t) m/s
///   bias           force bias (5.7), w = [0, 0.1, 0] + 0.05 sin(0.1 t) + w_n N, sigma 0.05 N
///   noise          measurement noise (5.8), y = x + 0.01 sin(t) + v_n, sigma(v_n) = 0.02
///   saturation     follower thrust limits |X| <= 2 N, |Y| <= 1.5 N, |N| <= 1.5 N m
///   all            model errors + current + bias + noise, no limits (as Fig. 5.8: the thesis
///                  imposes none since the combined disturbance exceeds the actuators)
///   all_saturated  everything, thrust limits included
std::vector<StudyCase> robustness_cases();

/// One point of the degradation study (issue 5): a sweep, the swept value and the case.
struct DegradationPoint {
  /// "bernoulli" (x = loss rate), "gilbert_elliott" (x = loss rate, 1 s mean bursts) or
  /// "report_period" (x = report period, s, lossless).
  std::string sweep;
  double x = 0.0;
  StudyCase study_case;
};

/// The degradation study: the scenario's follower behind a link (SimulationSetup::link) with
/// 50 Hz own fixes and dead reckoning (EXTRAPOLATE), in this order:
///   bernoulli        loss rate 0, 0.1, ..., 0.7 of independent losses, 10 Hz reports
///   gilbert_elliott  the same rates in bursts of 1 s mean (Gilbert chain), 10 Hz reports
///   report_period    0.1, 0.2, 0.5, 1, 2, 3, 5, 10 s, lossless (AIS class A reports every
///                    2-10 s under way, every 3 min at anchor; the fleet runs 10 Hz)
/// Case names: bernoulli_30, gilbert_elliott_30, report_period_2 (x in %, s, "0p5" for 0.5).
std::vector<DegradationPoint> degradation_points();

/// The AIS-rate study (issue 7, item 3; docs/ais_rate.md): the full-scale UNREP scenarios
/// ais.oc and ais.vv (common/config/scenarios/ais_*.pbtxt) from the fleet's 10 Hz exact link
/// to AIS class A reporting, one effect at a time, in this order:
///   ten_hz_exact    exact reports every 0.1 s (= the baselines ais.oc.10hz, ais.vv.10hz)
///   ais_rates       class A intervals (10 s / 3 1/3 s / 6 s), exact values, true source time
///   ais_quantized   ... and every report through the AIS codec (nmea::quantize)
///   ais             ... with the values of the 1 Hz GNSS fix before transmission (0-1 s old),
///                   arriving U[0, 1] s after it, stamped with the fix time its UTC second
///                   gives (nmea::ais_fix_time_ns): the scenario as it is
///   ais_arrival     ais stamped with the arrival instead (H3's first model)
///   ais_blend_3s    ais with each new report brought in over 3 s (link.report_blend_s)
///   ais_loss_10     ais and 10 % of the reports lost, independently
///   ais_hold        the scenario with HOLD between samples instead of dead reckoning
std::vector<StudyCase> ais_rate_cases();

/// A time window of a run, [from_s, to_s].
struct StationWindow {
  std::string name;
  std::string description;
  double from_s = 0.0, to_s = 0.0;
};

/// The windows of the AIS-rate scenarios' manoeuvre (ais_oc.pbtxt): steady at 12 kn
/// (300-600 s), the turn and a minute after it (600-780 s), steady at 16 kn (1150-1300 s).
std::vector<StationWindow> ais_rate_windows();
/// The same windows of the thrust-limited variants ais.oc.8kn, ais.vv.8kn (8 kn, then 9 kn):
/// steady_8kn 300-600 s, turn 600-780 s, steady_9kn 1150-1300 s.
std::vector<StationWindow> ais_rate_windows_8kn();

/// How close the follower holds its station over a window. Errors are those of the true
/// follower pose from the true reference pose, in the leader's axes (x along its heading,
/// y to starboard): along = [cos psi_m, sin psi_m] . (p - p_r), across = [-sin psi_m,
/// cos psi_m] . (p - p_r), heading = wrap(psi - psi_r). Thrust is the applied body thrust.
struct StationStats {
  long samples = 0;
  double mean_abs_along_m = 0.0, max_abs_along_m = 0.0;
  double mean_abs_across_m = 0.0, max_abs_across_m = 0.0;
  double mean_abs_heading_rad = 0.0, max_abs_heading_rad = 0.0;
  /// Means and maxima of |X| (N), |Y| (N), |N| (N m).
  Eigen::Vector3d mean_abs_tau_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_abs_tau_b = Eigen::Vector3d::Zero();
  /// Share of the window's control steps with any thrust axis clipped by the limits.
  double saturated_fraction = 0.0;
};

/// One run with its per-window station statistics (in the order of `windows`).
struct StationRun {
  Summary summary;
  std::vector<StationStats> windows;
};

/// Runs `setup` and computes the statistics of each window.
StationRun run_station_keeping(const SimulationSetup& setup,
                               const std::vector<StationWindow>& windows);

/// The AIS-rate study's tables (docs/ais_rate.md, "The table"): for each scheme (ais.oc,
/// ais.vv, and ais.vv with coordination.acceleration_feedforward; then the thrust-limited
/// ais.oc.8kn and ais.vv.8kn with the feedforward, on ais_rate_windows_8kn()), each case of
/// ais_rate_cases() and each window of ais_rate_windows(): mean / max |along|, |across| (m),
/// |heading| (deg), mean / max |X|, |Y| (kN), |N| (MN m), the share of steps saturated, and
/// the reports the link accepted.
/// Markdown, deterministic (seed 1). About 20 runs of 1300 s at 20 Hz: under 3 s.
std::string ais_rate_tables();

/// Names of the studies study_cases() knows, sorted ("ais_rate", "degradation", "robustness").
std::vector<std::string> study_names();

/// The cases of the study `name` (one of study_names()).
/// @throws std::invalid_argument naming the valid studies for any other name.
std::vector<StudyCase> study_cases(std::string_view name);

}  // namespace alongside::sim
