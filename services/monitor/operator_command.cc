#include "services/monitor/operator_command.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <utility>

#include "common/ais/validate.h"

namespace alongside::monitor {
namespace {

using json = nlohmann::json;
constexpr double kPi = std::numbers::pi;

Refusal refuse(std::string field, std::string message) {
  return Refusal{std::move(field), std::move(message)};
}

/// The value as the page sent it, shortened for a message.
std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

std::string number_text(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

/// Parses a JSON object body; a refusal for malformed JSON, an empty or oversized body, or a
/// body that is not an object.
std::variant<json, Refusal> parse_object(std::string_view body, std::size_t max_bytes) {
  if (body.size() > max_bytes) {
    return refuse("(body)", "body of " + std::to_string(body.size()) + " bytes: at most " +
                                std::to_string(max_bytes));
  }
  json j;
  try {
    j = json::parse(body.begin(), body.end());
  } catch (const json::exception& e) {  // parse_error; out_of_range for a number overflow
    std::string what = e.what();
    // "[json.exception.parse_error.101] parse error at line 1, column 2: ..." -> "parse ...".
    if (const auto at = what.find("] "); at != std::string::npos) what = what.substr(at + 2);
    return refuse("(body)", "malformed JSON: " + what);
  }
  if (!j.is_object()) {
    return refuse("(body)", "expected a JSON object, got " + std::string(j.type_name()));
  }
  return j;
}

/// Every key of `j` is in `allowed` (a refusal naming the first that is not).
std::optional<Refusal> only_keys(const json& j, std::initializer_list<std::string_view> allowed,
                                 std::string_view command) {
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (std::string_view a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      return refuse(key, "unknown key \"" + key + "\"" +
                             (command.empty() ? "" : " for command " + std::string(command)) +
                             " (expected " + list + ")");
    }
  }
  return std::nullopt;
}

/// A finite number in [lo, hi] under `key`.
std::variant<double, Refusal> number_in(const json& j, const char* key, double lo, double hi,
                                        const std::string& range) {
  const auto it = j.find(key);
  if (it == j.end())
    return refuse(key, std::string(key) + " missing: expected a number in " + range);
  if (!it->is_number()) {
    return refuse(key, std::string(key) + " = " + shown(*it) + ": expected a number in " + range);
  }
  const double x = it->get<double>();
  if (!std::isfinite(x) || x < lo || x > hi) {
    return refuse(key, std::string(key) + " = " + shown(*it) + ": expected a number in " + range);
  }
  return x;
}

}  // namespace

std::variant<OperatorCommand, Refusal> parse_command(std::string_view body,
                                                     const CommandLimits& limits) {
  std::variant<json, Refusal> parsed = parse_object(body, limits.max_body_bytes);
  if (auto* r = std::get_if<Refusal>(&parsed)) return std::move(*r);
  const json& j = std::get<json>(parsed);

  const auto cmd = j.find("command");
  if (cmd == j.end()) {
    return refuse("command",
                  "command missing: expected set_station, switch_scheme, approach or break_away");
  }
  if (!cmd->is_string()) {
    return refuse("command", "command = " + shown(*cmd) +
                                 ": expected set_station, switch_scheme, approach or break_away");
  }
  const std::string name = cmd->get<std::string>();
  OperatorCommand out;
  if (name == "set_station") {
    out.action = ais::StationAction::kSetStation;
    if (auto r = only_keys(
            j, {"command", "confirm", "distance_m", "bearing_rad", "heading_offset_rad"}, name)) {
      return *r;
    }
  } else if (name == "switch_scheme") {
    out.action = ais::StationAction::kSwitchScheme;
    if (auto r = only_keys(j, {"command", "confirm", "scheme"}, name)) return *r;
  } else if (name == "approach") {
    out.action = ais::StationAction::kApproach;
    if (auto r = only_keys(j, {"command", "confirm"}, name)) return *r;
  } else if (name == "break_away") {
    out.action = ais::StationAction::kBreakAway;
    if (auto r = only_keys(j, {"command", "confirm"}, name)) return *r;
  } else {
    return refuse("command", "unknown command " + shown(*cmd) +
                                 " (field command: expected set_station, switch_scheme, "
                                 "approach or break_away)");
  }

  const auto confirm = j.find("confirm");
  if (confirm == j.end() || !confirm->is_boolean() || !confirm->get<bool>()) {
    return refuse("confirm",
                  "confirm " +
                      (confirm == j.end() ? std::string("missing") : "= " + shown(*confirm)) +
                      ": every command needs \"confirm\": true");
  }

  if (out.action == ais::StationAction::kSetStation) {
    const double min_d = limits.min_distance_m;
    auto d = number_in(j, "distance_m", min_d, 1e4, "[" + number_text(min_d) + ", 10000] m");
    if (auto* r = std::get_if<Refusal>(&d)) return std::move(*r);
    auto g = number_in(j, "bearing_rad", -kPi, kPi, "[-pi, pi] rad");
    if (auto* r = std::get_if<Refusal>(&g)) return std::move(*r);
    auto a = number_in(j, "heading_offset_rad", -kPi, kPi, "[-pi, pi] rad");
    if (auto* r = std::get_if<Refusal>(&a)) return std::move(*r);
    out.station =
        control::ReferenceOffset{std::get<double>(d), std::get<double>(g), std::get<double>(a)};
  } else if (out.action == ais::StationAction::kSwitchScheme) {
    const auto s = j.find("scheme");
    const std::string expected = ": expected \"observer_controller\" or \"virtual_vehicle\"";
    if (s == j.end()) return refuse("scheme", "scheme missing" + expected);
    if (s->is_string() && s->get<std::string>() == "observer_controller") {
      out.scheme = ais::Scheme::kObserverController;
    } else if (s->is_string() && s->get<std::string>() == "virtual_vehicle") {
      out.scheme = ais::Scheme::kVirtualVehicle;
    } else {
      return refuse("scheme", "scheme = " + shown(*s) + expected);
    }
  }
  return out;
}

std::variant<ais::StationSetpoint, Refusal> to_setpoint(const OperatorCommand& command,
                                                        const SetpointContext& context) {
  ais::StationSetpoint s;
  s.vessel_mmsi = context.vessel_mmsi;
  s.leader_mmsi = context.leader_mmsi;
  s.sequence_number = context.sequence_number;
  s.source_time_ns = context.source_time_ns;
  const control::ReferenceOffset& station = command.station ? *command.station : context.station;
  s.distance_m = station.distance_m;
  s.bearing_rad = station.bearing_rad;
  s.heading_offset_rad = station.heading_offset_rad;
  s.scheme = command.scheme;
  s.feedback = ais::Feedback::kUnspecified;
  s.action = command.action;
  const ais::Validation v = ais::validate(s);
  if (!v) return refuse(std::string(v.error().field), v.error().message());
  return s;
}

std::string_view command_name(ais::StationAction action) {
  return ais::station_action_name(action);
}

std::string_view action_idl_name(ais::StationAction action) {
  switch (action) {
    case ais::StationAction::kSetStation:
      return "ACTION_SET_STATION";
    case ais::StationAction::kSwitchScheme:
      return "ACTION_SWITCH_SCHEME";
    case ais::StationAction::kApproach:
      return "ACTION_APPROACH";
    case ais::StationAction::kBreakAway:
      return "ACTION_BREAK_AWAY";
  }
  return "ACTION_UNKNOWN";
}

std::variant<std::string, Refusal> parse_ack(std::string_view body) {
  std::variant<json, Refusal> parsed = parse_object(body, 4096);
  if (auto* r = std::get_if<Refusal>(&parsed)) return std::move(*r);
  const json& j = std::get<json>(parsed);
  if (auto r = only_keys(j, {"id"}, "")) return *r;
  const auto id = j.find("id");
  const std::string expected = ": expected an alarm id (a string, e.g. \"report_gap\")";
  if (id == j.end()) return refuse("id", "id missing" + expected);
  if (!id->is_string()) return refuse("id", "id = " + shown(*id) + expected);
  const std::string value = id->get<std::string>();
  bool printable = !value.empty() && value.size() <= 128;
  for (const char c : value) printable = printable && c >= 0x20 && c <= 0x7e;
  if (!printable) {
    return refuse("id", "id = " + shown(*id) + ": expected 1 to 128 printable ASCII characters");
  }
  return value;
}

std::optional<OperatorToken> load_operator_token(const std::string& file_path,
                                                 const char* env_value) {
  OperatorToken t;
  std::string raw;
  if (!file_path.empty()) {
    t.source = "file " + file_path;
    std::ifstream in(file_path, std::ios::binary);
    if (!in) throw TokenError("--operator-token-file " + file_path + ": cannot be read");
    raw.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) throw TokenError("--operator-token-file " + file_path + ": read failed");
  } else if (env_value != nullptr && *env_value != '\0') {
    t.source = std::string("environment ") + kTokenEnvironmentVariable;
    raw = env_value;
  } else {
    return std::nullopt;
  }
  const std::string what = file_path.empty() ? std::string(kTokenEnvironmentVariable)
                                             : "--operator-token-file " + file_path;
  const auto space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  std::size_t b = 0, e = raw.size();
  while (b < e && space(raw[b])) ++b;
  while (e > b && space(raw[e - 1])) --e;
  t.value = raw.substr(b, e - b);
  if (t.value.size() < kMinTokenLength) {
    throw TokenError(what + ": the token has " + std::to_string(t.value.size()) +
                     " characters after trimming, at least " + std::to_string(kMinTokenLength) +
                     " are needed");
  }
  for (std::size_t i = 0; i < t.value.size(); ++i) {
    const auto c = static_cast<unsigned char>(t.value[i]);
    if (c < 0x21 || c > 0x7e) {
      throw TokenError(what + ": character " + std::to_string(i + 1) + " (code " +
                       std::to_string(c) + ") is not printable ASCII without spaces (0x21-0x7e)");
    }
  }
  return t;
}

bool constant_time_equal(std::string_view expected, std::string_view presented) {
  // One pass over the presented token whatever its content; the expected one is indexed
  // modulo its length so that no branch depends on either token's bytes.
  volatile unsigned char diff = expected.size() == presented.size() ? 0 : 1;
  if (expected.empty()) return presented.empty();
  for (std::size_t i = 0; i < presented.size(); ++i) {
    diff = diff |
           static_cast<unsigned char>(static_cast<unsigned char>(presented[i]) ^
                                      static_cast<unsigned char>(expected[i % expected.size()]));
  }
  return diff == 0;
}

Authorization authorize(std::string_view header, const std::optional<std::string>& token) {
  if (!token) return Authorization::kReadOnly;
  const auto space = [](char c) { return c == ' ' || c == '\t'; };
  std::size_t b = 0, e = header.size();
  while (b < e && space(header[b])) ++b;
  while (e > b && space(header[e - 1])) --e;
  header = header.substr(b, e - b);
  constexpr std::string_view kScheme = "bearer";
  if (header.size() <= kScheme.size() || !space(header[kScheme.size()])) {
    return Authorization::kMissing;
  }
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(header[i])) != kScheme[i]) {
      return Authorization::kMissing;
    }
  }
  std::string_view presented = header.substr(kScheme.size());
  while (!presented.empty() && space(presented.front())) presented.remove_prefix(1);
  if (presented.empty()) return Authorization::kMissing;
  return constant_time_equal(*token, presented) ? Authorization::kOk : Authorization::kWrong;
}

ConsoleAccess console_access(bool secure, std::string_view identity, std::string_view role,
                             bool has_token) {
  ConsoleAccess a;
  if (secure && role != kOperatorRole) {
    a.role_refused = true;
    a.read_only_reason = "this monitor's identity '" + std::string(identity) + "' has role " +
                         (role.empty() ? std::string("(none)") : std::string(role)) + ", not " +
                         std::string(kOperatorRole);
    return a;
  }
  if (!has_token) {
    a.read_only_reason = std::string(kNoTokenReason);
    return a;
  }
  a.operator_allowed = true;
  return a;
}

}  // namespace alongside::monitor
