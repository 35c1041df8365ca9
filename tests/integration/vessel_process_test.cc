// alongside-vessel as the fleet runs it: the real process on a test-unique DDS domain, driven by
// a real ThrustCommand writer and heard by a real OwnShipState reader in this test, on a shared
// scaled clock (--epoch-unix-ns). Every wait has a deadline; nothing sleeps and hopes.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/messages.h"
#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using StateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using StaticReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using CommandWriter = dds::Writer<dds::ThrustCommand, dds::ThrustCommandPubSubType>;

// The vessel's documented defaults (services/vessel/main.cc).
constexpr std::uint32_t kDefaultMmsi = 257'000'002;
constexpr std::uint32_t kOtherMmsi = 257'000'009;
constexpr std::int64_t kStatePeriodNs = 20'000'000;  // --rate-hz 50 (the default)
constexpr double kTimeScale = 10.0;
constexpr std::uint8_t kUnderWayUsingEngine = 0;
constexpr std::uint8_t kNotUnderCommand = 2;  // the stale-command alarm on the wire

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "vessel_process_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// A DDS domain no other test process holds while this one runs (tests/common/test_domain.h).
int test_domain() { return testing::test_domain(); }

dds::ParticipantOptions participant_options() {
  dds::ParticipantOptions o;
  o.domain_id = test_domain();
  o.profiles_file = ALONGSIDE_PROFILES_FILE;
  o.insecure = true;  // the processes run insecure too (ALONGSIDE_INSECURE=1)
  return o;
}

std::vector<std::string> vessel_args(std::vector<std::string> extra) {
  extra.insert(extra.begin(), ALONGSIDE_VESSEL_BIN);
  return extra;
}

/// Collects states for `wall` while calling `each_tick` every 10 ms of wall time.
void run_for(StateReader& in, std::vector<ais::OwnShipState>& out, std::chrono::milliseconds wall,
             const std::function<void()>& each_tick) {
  const auto until = std::chrono::steady_clock::now() + wall;
  auto next_tick = std::chrono::steady_clock::now();
  for (auto now = std::chrono::steady_clock::now(); now < until;
       now = std::chrono::steady_clock::now()) {
    if (now >= next_tick) {
      each_tick();
      next_tick += 10ms;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        std::min(until, next_tick) - std::chrono::steady_clock::now());
    if (auto s = in.take(std::max(left, 0ms))) out.push_back(dds::to_plain(*s));
  }
  while (auto s = in.try_take()) out.push_back(dds::to_plain(*s));
}

TEST(VesselProcess, AppliesItsCommandsIgnoresOthersAndRaisesTheStaleAlarm) {
  dds::Participant participant(participant_options());
  StateReader states(participant, "alongside/own_ship_state", "own_ship_state_reader",
                     std::size_t{100000});
  StaticReader voyage(participant, "alongside/static_voyage_data", "static_voyage_data_reader");
  CommandWriter commands(participant, "alongside/thrust_command", "thrust_command_writer");

  // One scenario clock for the test and the vessel.
  const std::int64_t epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
  const dds::ScaledClock clock(kTimeScale,
                               std::chrono::system_clock::time_point(
                                   std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                       std::chrono::nanoseconds(epoch_ns))));
  // The 1.5 s timeout (150 ms wall) keeps a loaded machine's scheduling gaps from tripping it.
  testing::Process vessel(
      vessel_args({"--config", "t5.1", "--time-scale", "10", "--duration-s", "0", "--domain",
                   std::to_string(test_domain()), "--profiles", ALONGSIDE_PROFILES_FILE,
                   "--epoch-unix-ns", std::to_string(epoch_ns), "--command-timeout-s", "1.5"}),
      scratch("run"));
  ASSERT_TRUE(states.wait_for_match(20s)) << vessel.stderr_text();
  ASSERT_TRUE(commands.wait_for_match(20s)) << vessel.stderr_text();
  ASSERT_TRUE(states.take(10s).has_value()) << "no state within 10 s\n" << vessel.stderr_text();

  std::uint64_t seq = 0;
  auto send = [&](std::uint32_t mmsi, double force_x_n) {
    ais::ThrustCommand c;
    c.vessel_mmsi = mmsi;
    c.follower_id = 1;
    c.sequence_number = seq++;
    c.source_time_ns = clock.now_unix_ns();
    c.valid_for_ns = 2'000'000'000;
    c.force_x_n = force_x_n;
    (void)commands.write(dds::to_dds(c));
  };

  // Phase A, 1 wall s: commands for another vessel only (full astern): not applied.
  std::vector<ais::OwnShipState> a;
  run_for(states, a, 1000ms, [&] { send(kOtherMmsi, -50.0); });
  // Phase B, 3 wall s (30 scenario s): 2 N ahead for this vessel.
  std::vector<ais::OwnShipState> b;
  run_for(states, b, 3000ms, [&] { send(kDefaultMmsi, 2.0); });
  // Phase C: silence; the stale alarm must show within 10 wall s.
  const std::int64_t silent_from_ns = clock.now_ns();
  std::vector<ais::OwnShipState> c;
  bool alarm_seen = false;
  const auto c_until = std::chrono::steady_clock::now() + 10s;
  while (!alarm_seen && std::chrono::steady_clock::now() < c_until) {
    if (auto s = states.take(100ms)) {
      c.push_back(dds::to_plain(*s));
      alarm_seen = c.back().position.navigation_status == kNotUnderCommand &&
                   c.back().position.source_time_ns - epoch_ns > silent_from_ns;
    }
  }
  const bool alarm_logged = vessel.wait_for_stderr("alarm commands stale", 10s);
  const std::optional<dds::StaticVoyageData> ship = voyage.take(5s);

  vessel.signal(SIGTERM);
  const std::optional<int> code = vessel.wait(10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM\n" << vessel.stderr_text();
  EXPECT_EQ(*code, 0) << vessel.stderr_text();
  const std::string err = vessel.stderr_text();
  EXPECT_NE(err.find("stopped reason=signal"), std::string::npos) << err;
  EXPECT_EQ(err.find("commands_other_mmsi=0 "), std::string::npos) << err;
  EXPECT_NE(err.find("reason=other_mmsi"), std::string::npos) << err;
  EXPECT_TRUE(alarm_seen) << "no navigation_status 2 within 10 s of the last command\n" << err;
  EXPECT_TRUE(alarm_logged) << err;

  ASSERT_TRUE(ship.has_value()) << "no StaticVoyageData within 5 s";
  const ais::StaticVoyageData ship_plain = dds::to_plain(*ship);
  EXPECT_TRUE(ais::validate(ship_plain).ok());
  EXPECT_EQ(ship_plain.mmsi, kDefaultMmsi);
  EXPECT_EQ(ship_plain.to_bow_m + ship_plain.to_stern_m, 88);

  // Every state valid, from this vessel, on the 50 Hz scenario grid of the shared epoch.
  std::vector<ais::OwnShipState> all = a;
  all.insert(all.end(), b.begin(), b.end());
  all.insert(all.end(), c.begin(), c.end());
  ASSERT_GE(b.size(), 500U) << "3 wall s at 50 Hz x 10 is ~1500 states";
  std::uint64_t missing = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const ais::OwnShipState& s = all[i];
    SCOPED_TRACE("sequence_number " + std::to_string(s.position.sequence_number));
    ASSERT_TRUE(ais::validate(s).ok()) << ais::validate(s).error().message();
    EXPECT_EQ(s.position.mmsi, kDefaultMmsi);
    EXPECT_TRUE(s.linear_velocity_valid && s.yaw_rate_valid);
    EXPECT_EQ(s.position.source_time_ns - epoch_ns,
              static_cast<std::int64_t>(s.position.sequence_number) * kStatePeriodNs);
    if (i > 0) {
      ASSERT_GT(s.position.sequence_number, all[i - 1].position.sequence_number);
      missing += s.position.sequence_number - all[i - 1].position.sequence_number - 1;
    }
  }
  const std::uint64_t span =
      all.back().position.sequence_number - all.front().position.sequence_number + 1;
  EXPECT_LE(static_cast<double>(missing), 0.02 * static_cast<double>(span))
      << missing << " of " << span << " states missing";
  // Arrival rate: ~50 Hz of scenario time (500 per wall s at time scale 10) during phase B.
  const double b_rate_hz = static_cast<double>(b.size()) / 30.0;
  EXPECT_GT(b_rate_hz, 40.0);
  EXPECT_LT(b_rate_hz, 60.0);

  // Phase A: the other vessel's full astern did nothing; still stale, at rest.
  ASSERT_FALSE(a.empty());
  for (const ais::OwnShipState& s : a) {
    EXPECT_EQ(s.position.navigation_status, kNotUnderCommand);
    EXPECT_NEAR(s.surge_mps, 0.0, 1e-9);
  }
  // Phase B: under command, accelerating ahead in surge.
  std::size_t under_command = 0;
  for (const ais::OwnShipState& s : b) {
    if (s.position.navigation_status == kUnderWayUsingEngine) ++under_command;
  }
  EXPECT_GT(under_command, b.size() * 9 / 10);
  EXPECT_GT(b.back().surge_mps, 0.1) << "2 N for ~30 s on a 23.8 kg model";
  EXPECT_GT(b.back().surge_mps, b[b.size() / 2].surge_mps);
  EXPECT_GT(b[b.size() / 2].surge_mps, b.front().surge_mps);
  std::cout << "states=" << all.size() << " missing=" << missing << " b_rate_hz=" << b_rate_hz
            << " surge_end_mps=" << b.back().surge_mps << '\n';
}

TEST(VesselProcess, BadScenarioFieldExitsOneNamingIt) {
  const fs::path dir = scratch("bad_config");
  std::string text = config::builtin_scenario_text("t5.1");
  const std::string good = "east_m: 2 heading_rad: 0.78539816339744828 }";
  const auto at = text.find(good);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, good.size(), "east_m: 2 heading_rad: 99 }");
  const fs::path file = dir / "bad_vessel.pbtxt";
  std::ofstream(file) << text;

  testing::Process vessel(
      vessel_args({"--config", file.string(), "--domain", std::to_string(test_domain()),
                   "--profiles", ALONGSIDE_PROFILES_FILE}),
      dir / "out");
  const std::optional<int> code = vessel.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  const std::string err = vessel.stderr_text();
  EXPECT_NE(err.find(file.string()), std::string::npos) << err;
  EXPECT_NE(err.find("follower.initial_pose.heading_rad"), std::string::npos) << err;
}

TEST(VesselProcess, BadOverrideExitsOneNamingIt) {
  testing::Process vessel(vessel_args({"--set", "follower.initial_velocity.surge_m_s=nan"}),
                          scratch("bad_set"));
  const std::optional<int> code = vessel.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  EXPECT_NE(vessel.stderr_text().find("follower.initial_velocity.surge_m_s"), std::string::npos)
      << vessel.stderr_text();
}

TEST(VesselProcess, HelpListsEveryOption) {
  testing::Process vessel(vessel_args({"--help"}), scratch("help"));
  const std::optional<int> code = vessel.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  const std::string out = vessel.stdout_text();
  for (const char* option :
       {"--config", "--set", "--domain", "--profiles", "--time-scale", "--rate-hz", "--duration-s",
        "--epoch-unix-ns", "--mmsi", "--name", "--call-sign", "--origin-lat-deg",
        "--origin-lon-deg", "--command-timeout-s", "--latency-log", "--thrust-ramp-down-s",
        "--commit-lag-ms", "--log-level", "--help"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from\n" << out;
  }
}

}  // namespace
}  // namespace alongside
