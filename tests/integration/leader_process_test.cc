// alongside-leader as the fleet runs it: the real process on a test-unique DDS domain, heard by
// a real DDS reader in this test. Every wait has a deadline; nothing sleeps and hopes.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/model/angles.h"
#include "common/sim/scenario_setup.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;

// The leader's documented defaults (services/leader/main.cc).
constexpr std::uint32_t kDefaultMmsi = 257'000'001;
constexpr ais::GeoPoint kDefaultOrigin{63.45, 10.38};
constexpr double kReportPeriodS = 0.1;  // --rate-hz 10 (the default)

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "leader_process_test" /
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
  return o;
}

std::vector<std::string> leader_args(std::vector<std::string> extra) {
  extra.insert(extra.begin(), ALONGSIDE_LEADER_BIN);
  return extra;
}

TEST(LeaderProcess, PublishesTheScenarioTrackAtTenHzAndStopsCleanlyOnSigterm) {
  dds::Participant participant(participant_options());
  PositionReader reports(participant, "alongside/position_report", "position_report_reader",
                         std::size_t{100000});
  StaticReader voyage(participant, "alongside/static_voyage_data", "static_voyage_data_reader");

  testing::Process leader(
      leader_args({"--config", "t5.1", "--time-scale", "10", "--duration-s", "60", "--domain",
                   std::to_string(test_domain()), "--profiles", ALONGSIDE_PROFILES_FILE}),
      scratch("run"));
  ASSERT_TRUE(reports.wait_for_match(20s)) << leader.stderr_text();
  const std::optional<dds::PositionReport> first = reports.take(10s);
  ASSERT_TRUE(first.has_value()) << "no report within 10 s\n" << leader.stderr_text();

  // About 3 wall seconds (30 scenario s) of reports.
  std::vector<dds::PositionReport> got{*first};
  const auto until = std::chrono::steady_clock::now() + 3s;
  for (auto now = std::chrono::steady_clock::now(); now < until;
       now = std::chrono::steady_clock::now()) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - now);
    if (auto r = reports.take(left)) got.push_back(*r);
  }
  while (auto r = reports.try_take()) got.push_back(*r);

  // Static and voyage data: transient local, so it is there although we joined first or late.
  const std::optional<dds::StaticVoyageData> ship = voyage.take(5s);

  leader.signal(SIGTERM);
  const std::optional<int> code = leader.wait(10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM\n" << leader.stderr_text();
  EXPECT_EQ(*code, 0) << leader.stderr_text();
  EXPECT_NE(leader.stderr_text().find("stopped reason=signal"), std::string::npos)
      << leader.stderr_text();

  ASSERT_TRUE(ship.has_value()) << "no StaticVoyageData within 5 s";
  const ais::StaticVoyageData ship_plain = dds::to_plain(*ship);
  EXPECT_TRUE(ais::validate(ship_plain).ok());
  EXPECT_EQ(ship_plain.mmsi, kDefaultMmsi);
  EXPECT_EQ(ship_plain.name, "ALONGSIDE LEADER");
  EXPECT_EQ(ship_plain.to_bow_m + ship_plain.to_stern_m, 68);
  EXPECT_EQ(ship_plain.to_port_m + ship_plain.to_starboard_m, 12);

  // 3 wall s at time scale 10 and 10 Hz is ~300 reports; be generous to a loaded machine.
  ASSERT_GE(got.size(), 100U);
  const sim::SimulationSetup setup = sim::setup_from_config(config::load_scenario("t5.1"));
  const ais::LocalNedFrame frame(kDefaultOrigin);

  std::uint64_t missing = 0;
  std::optional<std::int64_t> epoch_ns;
  double max_position_error_m = 0.0, max_heading_error_rad = 0.0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const ais::PositionReport plain = dds::to_plain(got[i]);
    SCOPED_TRACE("sequence_number " + std::to_string(plain.sequence_number));
    ASSERT_TRUE(ais::validate(plain).ok()) << ais::validate(plain).error().message();
    EXPECT_EQ(plain.mmsi, kDefaultMmsi);
    EXPECT_EQ(plain.ais_class, ais::AisClass::kA);
    if (i > 0) {
      const ais::PositionReport prev = dds::to_plain(got[i - 1]);
      ASSERT_GT(plain.sequence_number, prev.sequence_number);
      missing += plain.sequence_number - prev.sequence_number - 1;
    }
    // Report k is the state at scenario time k / 10 Hz, stamped epoch + that time: every report
    // implies the same epoch, so successive ones are exactly 0.1 scenario s apart.
    const auto t_ns = static_cast<std::int64_t>(plain.sequence_number) * 100'000'000LL;
    if (!epoch_ns) epoch_ns = plain.source_time_ns - t_ns;
    EXPECT_NEAR(static_cast<double>(plain.source_time_ns - t_ns - *epoch_ns), 0.0, 1e3);

    const ais::Result<ais::PositionFix> fix = ais::decode(plain);
    ASSERT_TRUE(fix.ok());
    ASSERT_TRUE(fix.value().position && fix.value().heading_rad && fix.value().sog_mps &&
                fix.value().cog_rad);
    const double t_s = static_cast<double>(plain.sequence_number) * kReportPeriodS;
    const control::TrajectoryPoint want = setup.leader_plan.at(t_s);
    const Eigen::Vector2d p_n = frame.to_ned_2d(*fix.value().position);
    const double position_error_m = (p_n - want.eta_n.head<2>()).norm();
    max_position_error_m = std::max(max_position_error_m, position_error_m);
    EXPECT_LT(position_error_m, 0.05) << "t_s " << t_s;
    // Heading along the track tangent, and the course with it (no current, no sideslip to
    // speak of on the sine).
    const double tangent_rad = std::atan2(want.eta_dot_n.y(), want.eta_dot_n.x());
    const double heading_rad =
        frame.heading_in_frame(*fix.value().position, *fix.value().heading_rad);
    const double heading_error_rad = std::abs(model::wrap_to_pi(heading_rad - tangent_rad));
    max_heading_error_rad = std::max(max_heading_error_rad, heading_error_rad);
    EXPECT_LT(heading_error_rad, 0.01) << "t_s " << t_s;
    const double course_rad = frame.heading_in_frame(*fix.value().position, *fix.value().cog_rad);
    EXPECT_LT(std::abs(model::wrap_to_pi(course_rad - tangent_rad)), 0.02) << "t_s " << t_s;
    EXPECT_NEAR(*fix.value().sog_mps, want.eta_dot_n.head<2>().norm(), 1e-3) << "t_s " << t_s;
  }
  // Best effort over shared memory on one host: a lost sample is rare, not impossible.
  const std::uint64_t span = got.back().sequence_number() - got.front().sequence_number() + 1;
  EXPECT_LE(static_cast<double>(missing), 0.02 * static_cast<double>(span))
      << missing << " of " << span << " reports missing";
  RecordProperty("reports", static_cast<int>(got.size()));
  RecordProperty("missing", static_cast<int>(missing));
  std::cout << "reports=" << got.size() << " missing=" << missing
            << " max_position_error_m=" << max_position_error_m
            << " max_heading_error_rad=" << max_heading_error_rad << '\n';
}

TEST(LeaderProcess, BadScenarioFieldExitsOneNamingIt) {
  const fs::path dir = scratch("bad_config");
  std::string text = config::builtin_scenario_text("t5.1");
  const std::string good = "speed_m_s: 0.1";
  const auto at = text.find(good);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, good.size(), "speed_m_s: -5");
  const fs::path file = dir / "bad_leader.pbtxt";
  std::ofstream(file) << text;

  testing::Process leader(
      leader_args({"--config", file.string(), "--domain", std::to_string(test_domain()),
                   "--profiles", ALONGSIDE_PROFILES_FILE}),
      dir / "out");
  const std::optional<int> code = leader.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  const std::string err = leader.stderr_text();
  EXPECT_NE(err.find(file.string()), std::string::npos) << err;
  EXPECT_NE(err.find("leader.plan[0].sine.speed_m_s"), std::string::npos) << err;
}

TEST(LeaderProcess, BadOverrideAndBadNameExitOne) {
  {
    testing::Process leader(leader_args({"--set", "leader.plan[0].sine.amplitude_m=nan"}),
                            scratch("bad_set"));
    const std::optional<int> code = leader.wait(30s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 1);
    EXPECT_NE(leader.stderr_text().find("leader.plan[0].sine.amplitude_m"), std::string::npos)
        << leader.stderr_text();
  }
  {
    testing::Process leader(leader_args({"--name", "lower case"}), scratch("bad_name"));
    const std::optional<int> code = leader.wait(30s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 1);
    EXPECT_NE(leader.stderr_text().find("StaticVoyageData.name"), std::string::npos)
        << leader.stderr_text();
  }
}

TEST(LeaderProcess, HelpListsEveryOption) {
  testing::Process leader(leader_args({"--help"}), scratch("help"));
  const std::optional<int> code = leader.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  const std::string out = leader.stdout_text();
  for (const char* option : {"--config", "--set", "--domain", "--profiles", "--time-scale",
                             "--rate-hz", "--duration-s", "--mmsi", "--name", "--call-sign",
                             "--origin-lat-deg", "--origin-lon-deg", "--log-level", "--help"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from\n" << out;
  }
}

}  // namespace
}  // namespace alongside
