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

/// Names of the studies study_cases() knows, sorted ("robustness").
std::vector<std::string> study_names();

/// The cases of the study `name` (one of study_names()).
/// @throws std::invalid_argument naming the valid studies for any other name.
std::vector<StudyCase> study_cases(std::string_view name);

}  // namespace alongside::sim
