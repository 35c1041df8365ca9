#pragma once
// alongside::dds fault profiles: the per-process fault-injection schema
// (common/dds/fault_profile.proto, documented in docs/fault_injection.md), read strictly from
// Protobuf text format. An unknown field, a syntax error or an impossible value (a
// probability outside [0, 1], a negative delay, a blackout of zero length, ...) is refused with
// "<file>:<line>:<column>: <field path>: <reason>".
//
//   const faults::FaultProfile profile = load_fault_profile("deploy/faults/loss30.pbtxt");
//   FaultEngine engine(engine_config(profile));

#include <stdexcept>
#include <string>
#include <string_view>

#include "common/dds/fault_model.h"
#include "common/dds/fault_profile.pb.h"

namespace alongside::dds {

/// The environment variable naming the fault profile when ParticipantOptions::fault_profile is
/// empty.
inline constexpr const char* kFaultProfileEnv = "ALONGSIDE_FAULT_PROFILE";

/// A refused fault profile; what() is "<file>:<line>[:<column>]: [<field>: ]<reason>".
class FaultProfileError : public std::invalid_argument {
 public:
  FaultProfileError(const std::string& what, std::string file, int line, std::string field)
      : std::invalid_argument(what),
        file_(std::move(file)),
        line_(line),
        field_(std::move(field)) {}
  /// The file (or source name) refused.
  const std::string& file() const { return file_; }
  /// 1-based line of the first problem; 0 if unknown.
  int line() const { return line_; }
  /// Field path of the first problem ("rule[0].loss.bernoulli.p"); empty for syntax errors.
  const std::string& field() const { return field_; }

 private:
  std::string file_;
  int line_;
  std::string field_;
};

/// Parses and validates `text` (text format); `source` names it in errors.
/// @throws FaultProfileError on any syntax, unknown-field or range problem.
faults::FaultProfile parse_fault_profile(std::string_view text, const std::string& source);

/// Reads, parses and validates the file at `path`.
/// @throws FaultProfileError (also when the file cannot be read).
faults::FaultProfile load_fault_profile(const std::string& path);

/// The engine configuration of a validated profile (GE helper fields resolved to chains).
FaultEngineConfig engine_config(const faults::FaultProfile& profile);

}  // namespace alongside::dds
