#pragma once
// Named parameter studies as data: each case is a list of `--set path=value` overrides
// (common/config/scenario_loader.h) applied on top of a scenario, shared by the scenario tests
// and `alongside-sim --study`.

#include <string>
#include <string_view>
#include <vector>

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

/// Names of the studies study_cases() knows, sorted ("degradation", "robustness").
std::vector<std::string> study_names();

/// The cases of the study `name` (one of study_names()).
/// @throws std::invalid_argument naming the valid studies for any other name.
std::vector<StudyCase> study_cases(std::string_view name);

}  // namespace alongside::sim
