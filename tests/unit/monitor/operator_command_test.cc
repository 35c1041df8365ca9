// alongside::operator_command (services/monitor/operator_command.h): the console's command and
// ack bodies, the StationSetpoint they make, and the operator token.
#include "services/monitor/operator_command.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <variant>

namespace alongside::monitor {
namespace {

constexpr double kPi = std::numbers::pi;

OperatorCommand parsed_ok(const std::string& body, const CommandLimits& limits = {}) {
  auto r = parse_command(body, limits);
  if (const auto* refusal = std::get_if<Refusal>(&r)) {
    ADD_FAILURE() << body << " refused: " << refusal->message;
    return {};
  }
  return std::get<OperatorCommand>(r);
}

Refusal refused(const std::string& body, const CommandLimits& limits = {}) {
  auto r = parse_command(body, limits);
  if (std::holds_alternative<OperatorCommand>(r)) {
    ADD_FAILURE() << body << " accepted";
    return {};
  }
  return std::get<Refusal>(r);
}

TEST(ParseCommand, TheFourCommands) {
  const OperatorCommand set = parsed_ok(
      R"({"command": "set_station", "distance_m": 3.0, "bearing_rad": 1.5708,
          "heading_offset_rad": -0.25, "confirm": true})");
  EXPECT_EQ(set.action, ais::StationAction::kSetStation);
  ASSERT_TRUE(set.station.has_value());
  EXPECT_EQ(set.station->distance_m, 3.0);
  EXPECT_EQ(set.station->bearing_rad, 1.5708);
  EXPECT_EQ(set.station->heading_offset_rad, -0.25);
  EXPECT_EQ(set.scheme, ais::Scheme::kUnspecified);

  const OperatorCommand vv =
      parsed_ok(R"({"command": "switch_scheme", "scheme": "virtual_vehicle", "confirm": true})");
  EXPECT_EQ(vv.action, ais::StationAction::kSwitchScheme);
  EXPECT_EQ(vv.scheme, ais::Scheme::kVirtualVehicle);
  EXPECT_FALSE(vv.station.has_value());
  EXPECT_EQ(
      parsed_ok(R"({"command":"switch_scheme","scheme":"observer_controller","confirm":true})")
          .scheme,
      ais::Scheme::kObserverController);

  EXPECT_EQ(parsed_ok(R"({"command": "approach", "confirm": true})").action,
            ais::StationAction::kApproach);
  EXPECT_EQ(parsed_ok(R"({"confirm": true, "command": "break_away"})").action,
            ais::StationAction::kBreakAway);
  // Integers are numbers too; the range ends are in.
  const OperatorCommand ends = parsed_ok(
      R"({"command":"set_station","distance_m":10000,"bearing_rad":-3.141592653589793,
          "heading_offset_rad":3.141592653589793,"confirm":true})");
  EXPECT_EQ(ends.station->distance_m, 1e4);
  EXPECT_EQ(ends.station->bearing_rad, -kPi);
}

TEST(ParseCommand, RefusalsNameTheField) {
  struct Case {
    std::string body;
    std::string field;
    std::string in_message;
  };
  const Case cases[] = {
      {"", "(body)", "malformed JSON"},
      {"{\"command\": \"approach\", ", "(body)", "malformed JSON"},
      {"[1, 2]", "(body)", "expected a JSON object, got array"},
      {"\"approach\"", "(body)", "got string"},
      {R"({"confirm": true})", "command", "command missing"},
      {R"({"command": 3, "confirm": true})", "command", "command = 3"},
      {R"({"command": "self_destruct", "confirm": true})", "command",
       "unknown command \"self_destruct\""},
      {R"({"command": "approach"})", "confirm", "confirm missing"},
      {R"({"command": "approach", "confirm": false})", "confirm", "confirm = false"},
      {R"({"command": "approach", "confirm": "yes"})", "confirm", "confirm = \"yes\""},
      {R"({"command": "approach", "confirm": true, "distance_m": 3})", "distance_m",
       "unknown key \"distance_m\" for command approach"},
      {R"({"command": "break_away", "confirm": true, "force": true})", "force",
       "unknown key \"force\""},
      {R"({"command": "set_station", "bearing_rad": 0, "heading_offset_rad": 0,
           "confirm": true})",
       "distance_m", "distance_m missing"},
      {R"({"command": "set_station", "distance_m": "3", "bearing_rad": 0,
           "heading_offset_rad": 0, "confirm": true})",
       "distance_m", "distance_m = \"3\": expected a number in [0, 10000] m"},
      {R"({"command": "set_station", "distance_m": -1, "bearing_rad": 0,
           "heading_offset_rad": 0, "confirm": true})",
       "distance_m", "distance_m = -1"},
      {R"({"command": "set_station", "distance_m": 1e400, "bearing_rad": 0,
           "heading_offset_rad": 0, "confirm": true})",
       "(body)", "malformed JSON: number overflow parsing '1e400'"},
      {R"({"command": "set_station", "distance_m": 3, "bearing_rad": 4,
           "heading_offset_rad": 0, "confirm": true})",
       "bearing_rad", "bearing_rad = 4: expected a number in [-pi, pi] rad"},
      {R"({"command": "set_station", "distance_m": 3, "bearing_rad": 0,
           "heading_offset_rad": null, "confirm": true})",
       "heading_offset_rad", "heading_offset_rad = null"},
      {R"({"command": "set_station", "distance_m": 3, "bearing_rad": 0,
           "heading_offset_rad": 0, "confirm": true, "scheme": "virtual_vehicle"})",
       "scheme", "unknown key \"scheme\" for command set_station"},
      {R"({"command": "switch_scheme", "confirm": true})", "scheme", "scheme missing"},
      {R"({"command": "switch_scheme", "scheme": "pid", "confirm": true})", "scheme",
       "scheme = \"pid\": expected \"observer_controller\" or \"virtual_vehicle\""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.body);
    const Refusal r = refused(c.body);
    EXPECT_EQ(r.field, c.field);
    EXPECT_NE(r.message.find(c.in_message), std::string::npos) << r.message;
    if (c.field != "(body)") {
      EXPECT_NE(r.message.find(c.field), std::string::npos) << "the message names the field";
    }
  }
}

TEST(ParseCommand, DistanceUnderTheMinimumSeparationIsRefused) {
  const CommandLimits limits{.min_distance_m = 0.8};
  const std::string near =
      R"({"command":"set_station","distance_m":0.5,"bearing_rad":0,"heading_offset_rad":0,)"
      R"("confirm":true})";
  const Refusal r = refused(near, limits);
  EXPECT_EQ(r.field, "distance_m");
  EXPECT_NE(r.message.find("[0.8, 10000] m"), std::string::npos) << r.message;
  EXPECT_EQ(parsed_ok(near).station->distance_m, 0.5);  // without the limit
}

TEST(ParseCommand, OversizedBodyIsRefused) {
  const std::string body =
      R"({"command":"approach","confirm":true,"pad":")" + std::string(5000, 'x') + "\"}";
  const Refusal r = refused(body);
  EXPECT_EQ(r.field, "(body)");
  EXPECT_NE(r.message.find("at most 4096"), std::string::npos) << r.message;
}

TEST(ToSetpoint, FillsIdentitiesTimeAndTheStationInForce) {
  const SetpointContext ctx{.vessel_mmsi = 257'000'002,
                            .leader_mmsi = 257'000'001,
                            .sequence_number = 7,
                            .source_time_ns = 1'700'000'000'000'000'000,
                            .station = {1.0, -kPi / 2, 0.0}};
  const auto set = to_setpoint(parsed_ok(R"({"command":"set_station","distance_m":3,)"
                                         R"("bearing_rad":1.5,"heading_offset_rad":0.1,)"
                                         R"("confirm":true})"),
                               ctx);
  ASSERT_TRUE(std::holds_alternative<ais::StationSetpoint>(set));
  const ais::StationSetpoint& s = std::get<ais::StationSetpoint>(set);
  EXPECT_EQ(s.vessel_mmsi, 257'000'002U);
  EXPECT_EQ(s.leader_mmsi, 257'000'001U);
  EXPECT_EQ(s.sequence_number, 7U);
  EXPECT_EQ(s.source_time_ns, 1'700'000'000'000'000'000);
  EXPECT_EQ(s.distance_m, 3.0);
  EXPECT_EQ(s.bearing_rad, 1.5);
  EXPECT_EQ(s.heading_offset_rad, 0.1);
  EXPECT_EQ(s.action, ais::StationAction::kSetStation);
  EXPECT_EQ(s.scheme, ais::Scheme::kUnspecified);
  EXPECT_EQ(s.feedback, ais::Feedback::kUnspecified);

  // The others carry the station in force.
  for (const char* body :
       {R"({"command":"approach","confirm":true})", R"({"command":"break_away","confirm":true})",
        R"({"command":"switch_scheme","scheme":"virtual_vehicle",)"
        R"("confirm":true})"}) {
    SCOPED_TRACE(body);
    const auto r = to_setpoint(parsed_ok(body), ctx);
    ASSERT_TRUE(std::holds_alternative<ais::StationSetpoint>(r));
    const ais::StationSetpoint& o = std::get<ais::StationSetpoint>(r);
    EXPECT_EQ(o.distance_m, 1.0);
    EXPECT_EQ(o.bearing_rad, -kPi / 2);
    EXPECT_EQ(o.heading_offset_rad, 0.0);
  }
  const auto sw = to_setpoint(
      parsed_ok(R"({"command":"switch_scheme","scheme":"virtual_vehicle","confirm":true})"), ctx);
  EXPECT_EQ(std::get<ais::StationSetpoint>(sw).action, ais::StationAction::kSwitchScheme);
  EXPECT_EQ(std::get<ais::StationSetpoint>(sw).scheme, ais::Scheme::kVirtualVehicle);
}

TEST(ToSetpoint, ValidatorRefusalsNameTheWireField) {
  SetpointContext ctx{.vessel_mmsi = 257'000'002,
                      .leader_mmsi = 12,
                      .sequence_number = 1,
                      .source_time_ns = 1,
                      .station = {}};
  auto r = to_setpoint(parsed_ok(R"({"command":"approach","confirm":true})"), ctx);
  ASSERT_TRUE(std::holds_alternative<Refusal>(r));
  EXPECT_EQ(std::get<Refusal>(r).field, "StationSetpoint.leader_mmsi");
  EXPECT_NE(std::get<Refusal>(r).message.find("StationSetpoint.leader_mmsi"), std::string::npos);
  ctx.leader_mmsi = 257'000'001;
  ctx.station.distance_m = -1.0;  // a station in force out of range
  r = to_setpoint(parsed_ok(R"({"command":"break_away","confirm":true})"), ctx);
  ASSERT_TRUE(std::holds_alternative<Refusal>(r));
  EXPECT_EQ(std::get<Refusal>(r).field, "StationSetpoint.distance_m");
}

TEST(CommandNames, BodyAndIdlNames) {
  EXPECT_EQ(command_name(ais::StationAction::kSetStation), "set_station");
  EXPECT_EQ(command_name(ais::StationAction::kSwitchScheme), "switch_scheme");
  EXPECT_EQ(command_name(ais::StationAction::kApproach), "approach");
  EXPECT_EQ(command_name(ais::StationAction::kBreakAway), "break_away");
  EXPECT_EQ(action_idl_name(ais::StationAction::kSetStation), "ACTION_SET_STATION");
  EXPECT_EQ(action_idl_name(ais::StationAction::kBreakAway), "ACTION_BREAK_AWAY");
}

TEST(ParseAck, IdOnly) {
  const auto ok = parse_ack(R"({"id": "cpa:257000001-257000099"})");
  ASSERT_TRUE(std::holds_alternative<std::string>(ok));
  EXPECT_EQ(std::get<std::string>(ok), "cpa:257000001-257000099");
  const std::pair<std::string, std::string> bad[] = {
      {"{", "(body)"},
      {"{}", "id"},
      {R"({"id": 3})", "id"},
      {R"({"id": ""})", "id"},
      {R"({"id": "a\nb"})", "id"},
      {R"({"id": "report_gap", "confirm": true})", "confirm"},
      {R"({"id": ")" + std::string(200, 'x') + "\"}", "id"},
  };
  for (const auto& [body, field] : bad) {
    SCOPED_TRACE(body);
    const auto r = parse_ack(body);
    ASSERT_TRUE(std::holds_alternative<Refusal>(r));
    EXPECT_EQ(std::get<Refusal>(r).field, field);
  }
}

class TokenFile : public ::testing::Test {
 protected:
  std::filesystem::path file(const std::string& content) {
    const auto p = std::filesystem::path(::testing::TempDir()) /
                   ("operator_token_" + std::to_string(::getpid()) + "_" + std::to_string(n_++));
    std::ofstream(p, std::ios::binary) << content;
    made_.push_back(p);
    return p;
  }
  void TearDown() override {
    for (const auto& p : made_) std::filesystem::remove(p);
  }

 private:
  int n_ = 0;
  std::vector<std::filesystem::path> made_;
};

TEST_F(TokenFile, FileTrimmedAndPreferredToTheEnvironment) {
  const auto p = file("  s3cret-token-0123456789\n");
  const auto t = load_operator_token(p.string(), "environment-token-0123456789");
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->value, "s3cret-token-0123456789");
  EXPECT_EQ(t->source, "file " + p.string());
}

TEST_F(TokenFile, EnvironmentWhenNoFileNoneWhenNeither) {
  const auto t = load_operator_token("", "  environment-token-0123456789 ");
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->value, "environment-token-0123456789");
  EXPECT_EQ(t->source, "environment ALONGSIDE_OPERATOR_TOKEN");
  EXPECT_FALSE(load_operator_token("", nullptr).has_value());
  EXPECT_FALSE(load_operator_token("", "").has_value());
}

TEST_F(TokenFile, BadTokensAreStartUpErrorsNamingTheSource) {
  const auto expect_error = [](const std::string& path, const char* env, const std::string& want) {
    try {
      (void)load_operator_token(path, env);
      ADD_FAILURE() << "no error for " << path << " / " << (env ? env : "(null)");
    } catch (const TokenError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  };
  expect_error("/nonexistent-dir/token", nullptr, "/nonexistent-dir/token: cannot be read");
  const auto short_file = file("short\n");
  expect_error(short_file.string(), nullptr, short_file.string() + ": the token has 5");
  const auto spaced = file("two words in the token file\n");
  expect_error(spaced.string(), nullptr, "character 4 (code 32)");
  expect_error("", "tooshort", "ALONGSIDE_OPERATOR_TOKEN: the token has 8");
}

TEST(ConstantTimeEqual, ContentAndLength) {
  EXPECT_TRUE(constant_time_equal("0123456789abcdef", "0123456789abcdef"));
  EXPECT_FALSE(constant_time_equal("0123456789abcdef", "0123456789abcdeF"));
  EXPECT_FALSE(constant_time_equal("0123456789abcdef", "0123456789abcde"));
  EXPECT_FALSE(constant_time_equal("0123456789abcdef", "0123456789abcdef0"));
  // The presented token repeating the expected one is not equal to it.
  EXPECT_FALSE(constant_time_equal("0123456789abcdef", "0123456789abcdef0123456789abcdef"));
  EXPECT_FALSE(constant_time_equal("0123456789abcdef", ""));
}

TEST(Authorize, BearerTokenCases) {
  const std::optional<std::string> token = "0123456789abcdef";
  EXPECT_EQ(authorize("Bearer 0123456789abcdef", token), Authorization::kOk);
  EXPECT_EQ(authorize("bearer   0123456789abcdef  ", token), Authorization::kOk);
  EXPECT_EQ(authorize("Bearer 0123456789abcdeX", token), Authorization::kWrong);
  EXPECT_EQ(authorize("Bearer x", token), Authorization::kWrong);
  EXPECT_EQ(authorize("", token), Authorization::kMissing);
  EXPECT_EQ(authorize("Bearer", token), Authorization::kMissing);
  EXPECT_EQ(authorize("Bearer    ", token), Authorization::kMissing);
  EXPECT_EQ(authorize("Basic MDEyMzQ1Njc4OWFiY2RlZg==", token), Authorization::kMissing);
  EXPECT_EQ(authorize("Bearer0123456789abcdef", token), Authorization::kMissing);
  EXPECT_EQ(authorize("Bearer 0123456789abcdef", std::nullopt), Authorization::kReadOnly);
  EXPECT_EQ(authorize("", std::nullopt), Authorization::kReadOnly);
}

// Issue 9: operator commands only from a monitor whose DDS identity has the operator role.
TEST(ConsoleAccess, TableOfModeRoleAndToken) {
  struct Case {
    bool secure;
    const char* identity;
    const char* role;
    bool token;
    bool allowed;
    bool role_refused;
    const char* reason;
  };
  const Case cases[] = {
      // insecure: the token alone decides (today's behaviour)
      {false, "", "", true, true, false, ""},
      {false, "", "", false, false, false, "the monitor has no operator token configured"},
      // secure, operator role: as insecure
      {true, "monitor", "operator", true, true, false, ""},
      {true, "monitor", "operator", false, false, false,
       "the monitor has no operator token configured"},
      // secure, another role: read-only whatever the token, the role named
      {true, "observer", "observer", true, false, true,
       "this monitor's identity 'observer' has role observer, not operator"},
      {true, "observer", "observer", false, false, true,
       "this monitor's identity 'observer' has role observer, not operator"},
      {true, "recorder", "recorder", true, false, true,
       "this monitor's identity 'recorder' has role recorder, not operator"},
      {true, "odd", "", true, false, true,
       "this monitor's identity 'odd' has role (none), not operator"},
      // role names are exact
      {true, "monitor", "Operator", true, false, true,
       "this monitor's identity 'monitor' has role Operator, not operator"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.identity) + "/" + c.role + (c.secure ? " secure" : " insecure") +
                 (c.token ? " token" : " no token"));
    const ConsoleAccess a = console_access(c.secure, c.identity, c.role, c.token);
    EXPECT_EQ(a.operator_allowed, c.allowed);
    EXPECT_EQ(a.role_refused, c.role_refused);
    EXPECT_EQ(a.read_only_reason, c.reason);
  }
}

}  // namespace
}  // namespace alongside::monitor
