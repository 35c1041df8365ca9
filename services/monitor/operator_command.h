#pragma once
// The fleet console's operator commands (docs/console.md "Operator commands"), apart from HTTP
// and DDS: the JSON body of POST /api/command parsed and checked into an ais::StationSetpoint,
// the body of POST /api/alarms/ack, and the operator token (where it comes from, and the
// Authorization header checked against it in constant time). nlohmann-json and ais only; no
// logging: every refusal comes back as a value naming the field.
//
// Commands (every one needs "confirm": true; any other key is refused by name):
//   {"command": "set_station", "distance_m": d, "bearing_rad": gamma, "heading_offset_rad":
//    alpha, "confirm": true}          -> action kSetStation, station (d, gamma, alpha);
//                                        d in [min_distance_m, 1e4] m, gamma and alpha in
//                                        [-pi, pi] rad (leader body frame, gamma + clockwise
//                                        from the bow; psi_r = psi_m + alpha)
//   {"command": "switch_scheme", "scheme": "observer_controller" | "virtual_vehicle", ...}
//                                     -> action kSwitchScheme, scheme
//   {"command": "approach", ...}      -> action kApproach
//   {"command": "break_away", ...}    -> action kBreakAway
// A command without station fields carries the station in force (SetpointContext::station:
// the follower's newest CoordinationStatus reference, else the scenario's), so a follower that
// falls back to (d, gamma, alpha) keeps where it is. Scheme and feedback stay kUnspecified
// ("keep the current one") except in switch_scheme.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>

#include "common/ais/messages.h"
#include "common/control/reference_vehicle.h"

namespace alongside::monitor {

/// Why a request was refused (HTTP 400): the field ("(body)" for the body as a whole) and a
/// message that names it.
struct Refusal {
  std::string field;
  std::string message;
  bool operator==(const Refusal&) const = default;
};

/// What parse_command() checks a body against.
struct CommandLimits {
  /// Smallest set_station distance_m accepted, m, >= 0: the monitor's min_separation_m (a
  /// station inside it would put the hulls together).
  double min_distance_m = 0.0;
  /// Largest body, bytes (the HTTP server refuses larger ones first, with 413).
  std::size_t max_body_bytes = 4096;
};

/// A parsed, checked command (before it has identities, a sequence number and a time).
struct OperatorCommand {
  ais::StationAction action = ais::StationAction::kSetStation;
  /// set_station's (d, gamma, alpha); nullopt for the other commands.
  std::optional<control::ReferenceOffset> station;
  ais::Scheme scheme = ais::Scheme::kUnspecified;  ///< switch_scheme only
};

/// Parses and checks one POST /api/command body (UTF-8 JSON object). @return the command, or
/// the first refusal: malformed JSON, not an object, "command" missing / not a string / not one
/// of the four, a key the command does not take, "confirm" not true, a field missing, not a
/// number (or not a string for scheme), not finite or out of range.
std::variant<OperatorCommand, Refusal> parse_command(std::string_view body,
                                                     const CommandLimits& limits = {});

/// What a StationSetpoint needs besides the command.
struct SetpointContext {
  std::uint32_t vessel_mmsi = 0;
  std::uint32_t leader_mmsi = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;  ///< the scenario clock, ns since the Unix epoch
  /// The station in force, carried by the commands that have none of their own.
  control::ReferenceOffset station;
};

/// The StationSetpoint for `command`, checked with ais::validate. @return it, or a refusal
/// naming the validator's field ("StationSetpoint.distance_m = ...").
std::variant<ais::StationSetpoint, Refusal> to_setpoint(const OperatorCommand& command,
                                                        const SetpointContext& context);

/// ais::station_action_name (the body's command names are the actions' names).
std::string_view command_name(ais::StationAction action);
/// "ACTION_SET_STATION", ... (the IDL's names).
std::string_view action_idl_name(ais::StationAction action);

/// Parses one POST /api/alarms/ack body: {"id": "<kind[:subject]>"} and nothing else; the id a
/// non-empty string of at most 128 printable ASCII characters. @return the id or a refusal.
std::variant<std::string, Refusal> parse_ack(std::string_view body);

// ---- the operator token ------------------------------------------------------------------------

/// The token's shortest accepted length, characters.
inline constexpr std::size_t kMinTokenLength = 16;
/// The environment variable read when no --operator-token-file is given.
inline constexpr const char* kTokenEnvironmentVariable = "ALONGSIDE_OPERATOR_TOKEN";

/// A token file or variable that cannot be used; what() names it and why.
class TokenError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OperatorToken {
  std::string value;
  std::string source;  ///< "file PATH" or "environment ALONGSIDE_OPERATOR_TOKEN" (for logs)
};

/// The operator token: the file's content (when `file_path` is not empty), else `env_value`
/// (the environment variable's value; null or empty: unset), trimmed of surrounding white
/// space. @return nullopt when neither is given (read-only console). @throws TokenError naming
/// the file or the variable: unreadable, shorter than kMinTokenLength after trimming, or with a
/// character outside printable ASCII 0x21-0x7e (it must fit an Authorization header as is).
std::optional<OperatorToken> load_operator_token(const std::string& file_path,
                                                 const char* env_value);

/// Equal contents, in time that depends on `presented`'s length only (not on where the first
/// difference is, nor on the expected token).
bool constant_time_equal(std::string_view expected, std::string_view presented);

enum class Authorization : std::uint8_t {
  kOk,        ///< "Bearer <the token>"
  kMissing,   ///< no Authorization header, or not a Bearer one (HTTP 401)
  kWrong,     ///< a Bearer token that is not the token (HTTP 403)
  kReadOnly,  ///< no token is configured: the console is read-only (HTTP 403)
};

/// Checks an Authorization header value ("" when absent) against the token (nullopt: none
/// configured). The scheme "Bearer" is case-insensitive; spaces around the token are ignored.
Authorization authorize(std::string_view authorization_header,
                        const std::optional<std::string>& token);

// ---- operator access and the DDS role (issue 9) ------------------------------------------------

/// The DDS Security role whose permissions allow publishing StationSetpoint
/// (deploy/security/make-pki.sh): only a monitor running as it may take operator commands.
inline constexpr std::string_view kOperatorRole = "operator";
/// Why a console without a token is read-only.
inline constexpr std::string_view kNoTokenReason = "the monitor has no operator token configured";

/// Whether the console takes operator logins and commands, and why not.
struct ConsoleAccess {
  /// A token is configured and the participant may publish StationSetpoint (insecure, or
  /// secure with role kOperatorRole): the setpoint writer is made, logins and commands are
  /// checked against the token.
  bool operator_allowed = false;
  /// Read-only because of the DDS role (a configured token is then ignored).
  bool role_refused = false;
  /// Why read-only ("" when operator_allowed): kNoTokenReason, or "this monitor's identity
  /// 'observer' has role observer, not operator".
  std::string read_only_reason;
};

/// The console's access from the participant's security (dds::Participant::secure(),
/// identity(), role()) and whether an operator token is configured. Insecure: the token alone
/// decides (today's behaviour; the console shows the insecure mode in red). Secure: the role
/// must be kOperatorRole, else read-only whatever the token, the role named in the reason.
ConsoleAccess console_access(bool secure, std::string_view identity, std::string_view role,
                             bool has_token);

}  // namespace alongside::monitor
