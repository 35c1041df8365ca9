// Loading, overriding, validating and defaulting scenarios (common/config/scenario.proto).
//
// A scenario comes from a file (protobuf text format or JSON) or from a builtin id. Loading
// always runs the same pipeline:
//   1. parse (unknown fields and syntax errors are reported with file:line:column),
//   2. apply `--set path=value` overrides,
//   3. validate: every FieldSpec option (required, finite, min/max/gt, repeated sizes), then
//      the semantic rules (rate ratio, gain matrices, gains needed by scheme and feedback),
//   4. fill defaults, so every optional scalar with a default and every optional sub-message
//      that holds defaulted fields can be read with plain getters.
// All problems found in one step are reported together in a single ConfigError.

#ifndef ALONGSIDE_COMMON_CONFIG_SCENARIO_LOADER_H_
#define ALONGSIDE_COMMON_CONFIG_SCENARIO_LOADER_H_

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/config/scenario.pb.h"

namespace alongside::config {

// A scenario that cannot be loaded. what() holds every problem found, one per line, each as
// "<source>:<line>: <field.path>: <message>", with "(allowed: [min, max] unit)" appended for
// range errors; the accessors describe the first problem.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& what, std::string source = {}, int line = 0,
              std::string field_path = {});

  // File name, "builtin:<id>" or "--set <path>=<value>"; empty if not tied to a source.
  const std::string& source() const { return source_; }
  // 1-based line in source, 0 if unknown.
  int line() const { return line_; }
  // Dotted field path such as "leader.plan[0].sine.speed_m_s"; empty for syntax errors.
  const std::string& field_path() const { return field_path_; }

 private:
  std::string source_;
  int line_ = 0;
  std::string field_path_;
};

// Loads a scenario file: .pbtxt, .txtpb or .textproto as protobuf text format, .json as the
// protobuf JSON mapping (lowerCamel or original proto field names). `overrides` are
// "path=value" strings as given to --set, for example "reference.distance_m=3",
// "coordination.gains.kp.diag=[20,50,20]", "leader.plan[0].sine.speed_m_s=0.2" or
// "coordination.feedback=output" (enum names are case-insensitive). Throws ConfigError.
Scenario load_scenario_file(const std::string& path,
                            const std::vector<std::string>& overrides = {});

// Loads a builtin scenario by id ("t3.1", "t3.2", "t3.3", "t5.1"; case-insensitive).
// Throws ConfigError for an unknown id or invalid overrides.
Scenario load_builtin_scenario(std::string_view id, const std::vector<std::string>& overrides = {});

// Loads the builtin scenario `file_or_id` names, or else the file at that path.
Scenario load_scenario(std::string_view file_or_id, const std::vector<std::string>& overrides = {});

// Ids of the builtin scenarios, sorted.
std::vector<std::string> builtin_scenario_ids();

// The text-format source of a builtin scenario, comments included (for --example).
// Throws ConfigError for an unknown id.
std::string builtin_scenario_text(std::string_view id);

// A human-readable listing of every field path with its type, unit, range, required/default,
// followed by the semantic rules and the override syntax (for --help-config).
std::string describe_schema();

// The 3x3 matrix of a gain: diag(diag) or `full` read row-major. Throws ConfigError unless
// exactly one of diag (3 values) or full (9 values) is given.
Eigen::Matrix3d gain_matrix(const Gain3& g);

}  // namespace alongside::config

#endif  // ALONGSIDE_COMMON_CONFIG_SCENARIO_LOADER_H_
