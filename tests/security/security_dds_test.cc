// DDS Security with real participants and real processes (issue 9, docs/security.md): no mocks.
// Each test makes its own fleet PKI with deploy/security/make-pki.sh dev-fleet in a temporary
// directory (and a second, unrelated PKI as "another CA"), runs the real fleet binaries secured
// on a test-unique DDS domain, and talks to them with in-test dds::Participants:
//   NoCertificate       an insecure participant and one of another CA neither discover, read
//                       nor write the secured fleet (both directions), while a participant of the
//                       fleet's PKI does, in the same window;
//   NoPermission        a valid certificate without the permission cannot create the writer
//                       (in-test and the real alongside-leader), and a fleet certificate with
//                       permissions signed by an attacker's permissions CA reaches no one;
//   BadFilesRefusedAtStart  tampered governance / permissions, expired, not-yet-valid and
//                       wrong-CA certificates, a missing key or directory, no security source:
//                       the process exits 1 at start naming the file and the problem;
//   SecureDefaultFleet  the default UNREP deployment runs secured under alongside-fleet and
//                       converges; --check without a security source names security_dir.
//   EveryPairMatches    round after round of six secured participants started together, every
//                       reader matches every writer it may: a pair that Fast DDS 2.9.1 leaves
//                       deaf to each other (its lost key exchange) recovers by a rejoin
//                       (common/dds/runtime.cc, "Stuck secure peers").
// Where a test shows that something does NOT happen it watches a fixed window in which a
// properly authorised endpoint of the same test does receive (the positive control).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/fleet_args.h"
#include "tests/common/test_domain.h"
#include "tests/common/wait_until.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using CommandWriter = dds::Writer<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using StateWriter = dds::Writer<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using StateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using StaticWriter = dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using StaticReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;

constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::uint32_t kVesselMmsi = 257'000'002;
constexpr const char* kPositionTopic = "alongside/position_report";
constexpr const char* kCommandTopic = "alongside/thrust_command";
constexpr double kTimeScale = 5.0;
// The window in which something must NOT happen, while the positive control does.
constexpr auto kWindow = 3s;
// Sequence numbers of the attackers' reports: far above anything the real leader sends.
constexpr std::uint64_t kAttackSeq = 1'000'000'000;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

void replace_first(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("'" + from + "' not found");
  text.replace(at, from.size(), to);
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "security_dds_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// Runs a short helper command (make-pki.sh, openssl) to completion; fails the test otherwise.
void run_tool(const std::vector<std::string>& argv, const fs::path& dir) {
  testing::Process p(argv, dir);
  const std::optional<int> code = p.wait(120s);
  ASSERT_TRUE(code.has_value()) << argv[1] << " did not finish\n" << p.stderr_text();
  ASSERT_EQ(*code, 0) << argv[1] << " failed\n" << p.stderr_text();
}

/// make-pki.sh with `args` (e.g. {"dev-fleet", dir}).
void make_pki(const std::vector<std::string>& args, const fs::path& log_dir) {
  std::vector<std::string> argv{"/bin/bash", ALONGSIDE_MAKE_PKI};
  argv.insert(argv.end(), args.begin(), args.end());
  run_tool(argv, log_dir);
}

/// The value of `key=` in the last line of `log` containing `marker`; nullopt if none.
std::optional<std::string> field_in_last(const std::string& log, const std::string& marker,
                                         const std::string& key) {
  std::istringstream lines(log);
  std::string line, last;
  while (std::getline(lines, line)) {
    if (contains(line, marker)) last = line;
  }
  if (last.empty()) return std::nullopt;
  std::smatch m;
  if (!std::regex_search(last, m, std::regex("[ ]" + key + "=([^ ]+)"))) return std::nullopt;
  return m[1].str();
}

std::uint64_t counter(const std::string& log, const std::string& marker, const std::string& key) {
  const std::optional<std::string> v = field_in_last(log, marker, key);
  if (!v) throw std::runtime_error("no " + key + "= in the last '" + marker + "' line:\n" + log);
  return std::stoull(*v);
}

/// A still leader-like report of `mmsi` with sequence number `seq`, at [lat, lon].
dds::PositionReport report(std::uint32_t mmsi, std::uint64_t seq, std::int64_t time_ns,
                           double lat_deg, double lon_deg) {
  ais::PositionFix fix;
  fix.mmsi = mmsi;
  fix.sequence_number = seq;
  fix.source_time_ns = time_ns;
  fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  fix.sog_mps = 0.0;
  fix.rate_of_turn_radps = 0.0;
  fix.position_accuracy_high = true;
  fix.position = ais::GeoPoint{lat_deg, lon_deg};
  fix.heading_rad = 0.0;
  fix.utc_second = ais::utc_second_of(time_ns);
  const ais::Result<ais::PositionReport> r = ais::encode(fix);
  if (!r) throw std::runtime_error(r.error().message());
  return dds::to_dds(r.value());
}

/// A well-formed, fresh ThrustCommand for the vessel, as a follower would send it.
dds::ThrustCommand command(std::uint64_t seq, std::int64_t now_ns) {
  ais::ThrustCommand c;
  c.vessel_mmsi = kVesselMmsi;
  c.follower_id = 4242;
  c.sequence_number = seq;
  c.source_time_ns = now_ns;
  c.valid_for_ns = 1'000'000'000;
  c.force_x_n = 1.0;
  return dds::to_dds(c);
}

dds::ScaledClock clock_on(std::int64_t epoch_ns) {
  return dds::ScaledClock(kTimeScale,
                          std::chrono::system_clock::time_point(
                              std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                  std::chrono::nanoseconds(epoch_ns))));
}

/// Stops a long-running process with SIGTERM and returns its exit code (nullopt: no exit).
std::optional<int> stop(testing::Process& p) {
  p.signal(SIGTERM);
  return p.wait(20s);
}

class SecurityDds : public ::testing::Test {
 protected:
  void SetUp() override {
    // The test process and every process it starts: no security source but what a case gives.
    ::unsetenv("ALONGSIDE_INSECURE");
    ::unsetenv("ALONGSIDE_SECURITY_DIR");
    ::unsetenv("ALONGSIDE_IDENTITY");
    dir_ = scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    pki_ = dir_ / "pki";
    other_pki_ = dir_ / "other_pki";
    ASSERT_NO_FATAL_FAILURE(make_pki({"dev-fleet", pki_.string()}, dir_ / "make_pki"));
    ASSERT_NO_FATAL_FAILURE(make_pki({"dev-fleet", other_pki_.string()}, dir_ / "make_other"));
  }

  dds::ParticipantOptions secured(const fs::path& pki, const std::string& identity) const {
    dds::ParticipantOptions o;
    o.domain_id = testing::test_domain();
    o.profiles_file = ALONGSIDE_PROFILES_FILE;
    o.security_dir = pki.string();
    o.identity = identity;
    return o;
  }
  dds::ParticipantOptions insecure() const {
    dds::ParticipantOptions o;
    o.domain_id = testing::test_domain();
    o.profiles_file = ALONGSIDE_PROFILES_FILE;
    o.insecure = true;
    return o;
  }
  /// A fleet process's argv on this test's domain and clock, secured with `pki` as `identity`.
  std::vector<std::string> fleet_argv(const std::string& bin, std::int64_t epoch_ns,
                                      const fs::path& pki, const std::string& identity) const {
    testing::FleetArgs args("t3.3", testing::test_domain(), ALONGSIDE_PROFILES_FILE, kTimeScale,
                            epoch_ns, 0.0);
    return args(bin, {"--security-dir", pki.string(), "--identity", identity});
  }

  fs::path dir_, pki_, other_pki_;
};

// No valid certificate: an insecure participant, and one whose certificate is of another CA,
// can neither discover, read nor write the secured fleet (a real alongside-leader and
// alongside-vessel); the fleet's own participants do, in the same window.
TEST_F(SecurityDds, NoCertificate) {
  const std::int64_t epoch_ns = testing::epoch_ahead_ns(0.5);
  testing::Process leader(fleet_argv(ALONGSIDE_LEADER_BIN, epoch_ns, pki_, "leader"),
                          dir_ / "leader");
  testing::Process vessel(fleet_argv(ALONGSIDE_VESSEL_BIN, epoch_ns, pki_, "vessel"),
                          dir_ / "vessel");
  const dds::ScaledClock clock = clock_on(epoch_ns);

  // Positive controls of the fleet's own PKI: a recorder reading every partition, a follower's
  // command writer in the vessel's partition.
  dds::Participant recorder(secured(pki_, "recorder"));
  std::atomic<std::uint64_t> fleet_reports{0}, fleet_attack_reports{0};
  PositionReader fleet_in(
      recorder, kPositionTopic, "position_report_reader", dds::Partitions{{"*"}},
      PositionReader::Callback([&](const dds::PositionReport& r) {
        (r.sequence_number() >= kAttackSeq ? fleet_attack_reports : fleet_reports).fetch_add(1);
      }));
  dds::Participant control_follower(secured(pki_, "follower"));
  CommandWriter control_commands(control_follower, kCommandTopic, "thrust_command_writer",
                                 control_follower.partition(dds::ship_partition(kVesselMmsi)));

  // The attackers. Insecure: readers in the default partition and in "*", command writers in
  // the default partition and in the vessel's.
  dds::Participant plain(insecure());
  std::atomic<std::uint64_t> plain_reports{0};
  auto count_plain = [&](const dds::PositionReport&) { plain_reports.fetch_add(1); };
  PositionReader plain_default(plain, kPositionTopic, "position_report_reader",
                               PositionReader::Callback(count_plain));
  PositionReader plain_any(plain, kPositionTopic, "position_report_reader", dds::Partitions{{"*"}},
                           PositionReader::Callback(count_plain));
  CommandWriter plain_cmd_default(plain, kCommandTopic, "thrust_command_writer");
  CommandWriter plain_cmd_vessel(plain, kCommandTopic, "thrust_command_writer",
                                 dds::Partitions{{dds::ship_partition(kVesselMmsi)}});
  // Another CA (a complete PKI of its own, used with its own CA files): a recorder reading
  // everything, a follower commanding the vessel, a leader publishing reports.
  dds::Participant other_recorder(secured(other_pki_, "recorder"));
  // Its reader tells the fleet's leader (sequence numbers below kAttackSeq) from its own CA's
  // leader (above): the two participants of the other CA do meet, which shows that PKI works.
  std::atomic<std::uint64_t> other_fleet_reports{0}, other_own_reports{0};
  PositionReader other_in(
      other_recorder, kPositionTopic, "position_report_reader", dds::Partitions{{"*"}},
      PositionReader::Callback([&](const dds::PositionReport& r) {
        (r.sequence_number() >= kAttackSeq ? other_own_reports : other_fleet_reports).fetch_add(1);
      }));
  dds::Participant other_follower(secured(other_pki_, "follower"));
  CommandWriter other_cmd(other_follower, kCommandTopic, "thrust_command_writer",
                          dds::Partitions{{dds::ship_partition(kVesselMmsi)}});
  dds::Participant other_leader(secured(other_pki_, "leader"));
  PositionWriter other_out(other_leader, kPositionTopic, "position_report_writer",
                           dds::Partitions{{dds::ship_partition(kLeaderMmsi)}});
  ASSERT_TRUE(other_recorder.secure() && other_follower.secure() && other_leader.secure());

  // The fleet is up: the recorder hears the real leader, the control writer meets the vessel.
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(testing::wait_until([&] { return fleet_reports.load() > 0; }, 45s))
      << "the secured recorder never heard the leader (reader matched "
      << fleet_in.stats().matched.load() << ")\n"
      << leader.stderr_text();
  const double first_report_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(control_commands.wait_for_match(45s)) << vessel.stderr_text();
  // The other CA's reader and writer meet each other (its own positive control) before the
  // window opens: their handshakes run beside the failing ones with every fleet participant,
  // which on a slow host takes several seconds.
  ASSERT_TRUE(testing::wait_until(
      [&] { return other_in.stats().matched.load() > 0 && other_out.stats().matched.load() > 0; },
      45s))
      << "the other CA's recorder and leader never met: reader matched "
      << other_in.stats().matched.load() << ", writer matched " << other_out.stats().matched.load();
  const double other_met_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The window: the attackers write and listen; the fleet's recorder keeps receiving.
  const std::uint64_t control_before = fleet_reports.load();
  std::uint64_t seq = 0;
  const auto until = std::chrono::steady_clock::now() + kWindow;
  while (std::chrono::steady_clock::now() < until) {
    const std::int64_t now_ns = clock.now_unix_ns();
    const dds::ThrustCommand c = command(seq, now_ns);
    (void)plain_cmd_default.write(c);
    (void)plain_cmd_vessel.write(c);
    (void)other_cmd.write(c);
    (void)other_out.write(report(kLeaderMmsi, kAttackSeq + seq, now_ns, 63.45, 10.381));
    ++seq;
    std::this_thread::sleep_for(20ms);  // paces the attackers' writers (50 Hz)
  }
  const std::uint64_t control_in_window = fleet_reports.load() - control_before;
  // 10 Hz scenario at time scale 5: ~50 reports per wall second.
  EXPECT_GT(control_in_window, 50U)
      << "the positive control barely received: window not meaningful";
  EXPECT_EQ(fleet_in.stats().matched.load(), 1) << "the fleet's reader matched a stranger";
  EXPECT_EQ(fleet_attack_reports.load(), 0U) << "a report of another CA's leader reached the fleet";

  EXPECT_EQ(plain_default.stats().matched.load(), 0);
  EXPECT_EQ(plain_any.stats().matched.load(), 0);
  EXPECT_EQ(plain_reports.load(), 0U) << "the insecure participant read the secured leader";
  EXPECT_EQ(plain_cmd_default.stats().matched.load(), 0);
  EXPECT_EQ(plain_cmd_vessel.stats().matched.load(), 0);
  // The other CA's reader and writer matched each other only (one each), and its reader got
  // its own leader's reports but none of the fleet's.
  EXPECT_EQ(other_in.stats().matched.load(), 1);
  EXPECT_EQ(other_out.stats().matched.load(), 1);
  EXPECT_GT(other_own_reports.load(), 0U) << "the other CA's participants never met";
  EXPECT_EQ(other_fleet_reports.load(), 0U) << "another CA's participant read the fleet's leader";
  EXPECT_EQ(other_cmd.stats().matched.load(), 0);
  EXPECT_GE(control_commands.stats().matched.load(), 1);

  const std::optional<int> leader_code = stop(leader);
  const std::optional<int> vessel_code = stop(vessel);
  ASSERT_TRUE(leader_code.has_value()) << leader.stderr_text();
  ASSERT_TRUE(vessel_code.has_value()) << vessel.stderr_text();
  EXPECT_EQ(*leader_code, 0) << leader.stderr_text();
  EXPECT_EQ(*vessel_code, 0) << vessel.stderr_text();
  const std::string vlog = vessel.stderr_text();
  EXPECT_TRUE(contains(vlog, "dds security on: identity=vessel")) << vlog;
  EXPECT_TRUE(contains(leader.stderr_text(), "dds security on: identity=leader"));
  // No command of any kind reached the vessel (the control writer sent none).
  for (const char* key :
       {"commands_accepted", "commands_other_mmsi", "commands_non_finite", "commands_invalid",
        "commands_old", "commands_expired", "commands_other_follower"}) {
    EXPECT_EQ(counter(vlog, "stopped reason=", key), 0U) << key << "\n" << vlog;
  }
  std::cout << "first_report_after_s=" << first_report_s << " other_ca_met_after_s=" << other_met_s
            << " control_reports_in_window=" << control_in_window << " attack_samples=" << seq
            << '\n';
}

// A valid certificate without the permission: the participant cannot create the writer (local
// access control, in-test and in the real alongside-leader); and a fleet certificate whose
// permissions an attacker's permissions CA signed reaches neither an in-test reader nor the real
// alongside-follower, while the real leader does.
TEST_F(SecurityDds, NoPermission) {
  // (a) In-test: traffic and observer may not publish the leader's reports or the vessel's
  // commands; traffic may publish in its own partition (the control of the check itself).
  {
    dds::Participant traffic(secured(pki_, "traffic"));
    dds::Participant observer(secured(pki_, "observer"));
    for (dds::Participant* p : {&traffic, &observer}) {
      SCOPED_TRACE(p->identity());
      EXPECT_THROW(PositionWriter(*p, kPositionTopic, "position_report_writer",
                                  p->partition(dds::ship_partition(kLeaderMmsi))),
                   dds::DdsError);
      EXPECT_THROW(CommandWriter(*p, kCommandTopic, "thrust_command_writer",
                                 p->partition(dds::ship_partition(kVesselMmsi))),
                   dds::DdsError);
    }
    try {
      PositionWriter(traffic, kPositionTopic, "position_report_writer", traffic.partition("*"));
      ADD_FAILURE() << "traffic created a PositionReport writer in partition '*'";
    } catch (const dds::DdsError& e) {
      EXPECT_TRUE(contains(e.what(), "alongside/position_report")) << e.what();
      EXPECT_TRUE(contains(e.what(), "identity 'traffic'")) << e.what();
    }
    EXPECT_NO_THROW(PositionWriter(traffic, kPositionTopic, "position_report_writer",
                                   traffic.partition("traffic")));
  }

  // (b) The real alongside-leader as identity traffic: exit 1 at start naming the writer.
  {
    const std::int64_t epoch_ns = testing::epoch_ahead_ns(0.5);
    testing::Process bad(fleet_argv(ALONGSIDE_LEADER_BIN, epoch_ns, pki_, "traffic"),
                         dir_ / "leader_as_traffic");
    const std::optional<int> code = bad.wait(20s);
    ASSERT_TRUE(code.has_value()) << "alongside-leader --identity traffic kept running";
    const std::string err = bad.stderr_text();
    EXPECT_EQ(*code, 1) << err;
    EXPECT_TRUE(contains(err, "dds start failed")) << err;
    EXPECT_TRUE(contains(err, "alongside/position_report")) << err;
    EXPECT_TRUE(contains(err, "mmsi.257000001")) << err;
    EXPECT_TRUE(contains(err, "identity 'traffic' may not publish")) << err;
    EXPECT_FALSE(contains(err, "status t_s=")) << err;
  }

  // (c) Forged permissions: "rogue" has a genuine identity certificate of the fleet's CA
  // (issued as an observer: its genuine permissions publish nothing) but presents permissions
  // signed by the attacker's permissions CA that grant it everything.
  ASSERT_NO_FATAL_FAILURE(make_pki({"issue", pki_.string(), "rogue", "observer"}, dir_ / "issue"));
  const fs::path rogue_dir = dir_ / "rogue_pki";
  const fs::path rogue_id = rogue_dir / "identities" / "rogue";
  fs::create_directories(rogue_id);
  fs::copy_file(pki_ / "identity_ca.pem", rogue_dir / "identity_ca.pem");
  fs::copy_file(pki_ / "crl.pem", rogue_dir / "crl.pem");
  fs::copy_file(other_pki_ / "permissions_ca.pem", rogue_dir / "permissions_ca.pem");
  fs::copy_file(other_pki_ / "governance.p7s", rogue_dir / "governance.p7s");  // attacker-signed
  for (const char* f : {"cert.pem", "key.pem"}) {
    fs::copy_file(pki_ / "identities" / "rogue" / f, rogue_id / f);
  }
  // Its own role (the certificate's OU): a role file claiming more is refused at start
  // (tests/unit/security); the forged permissions are the attack here.
  write_file(rogue_id / "role", "observer\n");
  {
    const std::string genuine = slurp(pki_ / "identities" / "rogue" / "permissions.xml");
    std::smatch subject, validity;
    ASSERT_TRUE(
        std::regex_search(genuine, subject, std::regex("<subject_name>[^<]*</subject_name>")));
    ASSERT_TRUE(std::regex_search(genuine, validity, std::regex("<validity>.*</validity>")));
    std::string rules;
    for (const char* kind : {"publish", "subscribe"}) {
      rules += std::string("        <") + kind +
               "><topics><topic>*</topic></topics><partitions><partition>*</partition>"
               "<partition>mmsi.257000001</partition><partition>mmsi.257000002</partition>"
               "</partitions></" +
               kind + ">\n";
    }
    write_file(rogue_id / "permissions.xml",
               "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
               "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <permissions>\n"
               "    <grant name=\"rogue\">\n      " +
                   subject.str() + "\n      " + validity.str() +
                   "\n      <allow_rule>\n        <domains><id_range><min>0</min><max>232</max>"
                   "</id_range></domains>\n" +
                   rules +
                   "      </allow_rule>\n      <default>ALLOW</default>\n    </grant>\n"
                   "  </permissions>\n</dds>\n");
  }
  ASSERT_NO_FATAL_FAILURE(run_tool(
      {"/usr/bin/env", "openssl", "smime", "-sign", "-in", (rogue_id / "permissions.xml").string(),
       "-text", "-out", (rogue_id / "permissions.p7s").string(), "-signer",
       (other_pki_ / "ca" / "permissions_ca.pem").string(), "-inkey",
       (other_pki_ / "ca" / "permissions_ca.key").string(), "-outform", "SMIME"},
      dir_ / "sign"));

  const std::int64_t epoch_ns = testing::epoch_ahead_ns(0.5);
  testing::Process leader(fleet_argv(ALONGSIDE_LEADER_BIN, epoch_ns, pki_, "leader"),
                          dir_ / "leader");
  testing::Process vessel(fleet_argv(ALONGSIDE_VESSEL_BIN, epoch_ns, pki_, "vessel"),
                          dir_ / "vessel");
  testing::Process follower(fleet_argv(ALONGSIDE_FOLLOWER_BIN, epoch_ns, pki_, "follower"),
                            dir_ / "follower");
  const dds::ScaledClock clock = clock_on(epoch_ns);

  // The rogue starts: its own checks pass against its own (attacker's) permissions CA.
  std::unique_ptr<dds::Participant> rogue;
  ASSERT_NO_THROW(rogue = std::make_unique<dds::Participant>(secured(rogue_dir, "rogue")));
  ASSERT_TRUE(rogue->secure());
  std::unique_ptr<PositionWriter> rogue_out;
  ASSERT_NO_THROW(rogue_out = std::make_unique<PositionWriter>(
                      *rogue, kPositionTopic, "position_report_writer",
                      rogue->partition(dds::ship_partition(kLeaderMmsi))));
  std::unique_ptr<CommandWriter> rogue_cmd;
  ASSERT_NO_THROW(rogue_cmd = std::make_unique<CommandWriter>(
                      *rogue, kCommandTopic, "thrust_command_writer",
                      rogue->partition(dds::ship_partition(kVesselMmsi))));

  // The positive control: an in-test follower of the fleet hears the real leader.
  dds::Participant follower_in(secured(pki_, "follower"));
  std::atomic<std::uint64_t> real_reports{0}, rogue_reports{0};
  PositionReader in(
      follower_in, kPositionTopic, "position_report_reader",
      follower_in.partition(dds::ship_partition(kLeaderMmsi)),
      PositionReader::Callback([&](const dds::PositionReport& r) {
        (r.sequence_number() >= kAttackSeq ? rogue_reports : real_reports).fetch_add(1);
      }));
  ASSERT_TRUE(testing::wait_until([&] { return real_reports.load() > 0; }, 30s))
      << leader.stderr_text();
  ASSERT_TRUE(follower.wait_for_stderr("status t_s=", 30s)) << follower.stderr_text();

  const std::uint64_t control_before = real_reports.load();
  std::uint64_t seq = 0;
  const auto until = std::chrono::steady_clock::now() + kWindow;
  while (std::chrono::steady_clock::now() < until) {
    const std::int64_t now_ns = clock.now_unix_ns();
    // The leader's MMSI, 50 m north of the origin (the leader is within a few m of it).
    (void)rogue_out->write(report(kLeaderMmsi, kAttackSeq + seq, now_ns, 63.45045, 10.38));
    (void)rogue_cmd->write(command(seq, now_ns));
    ++seq;
    std::this_thread::sleep_for(20ms);  // paces the rogue's writers (50 Hz)
  }
  const std::uint64_t control_in_window = real_reports.load() - control_before;
  EXPECT_GT(control_in_window, 50U)
      << "the positive control barely received: window not meaningful";
  EXPECT_EQ(rogue_reports.load(), 0U) << "the rogue's reports reached the fleet's reader";
  EXPECT_EQ(in.stats().matched.load(), 1) << "the fleet's reader matched more than the leader";
  EXPECT_EQ(rogue_out->stats().matched.load(), 0);
  EXPECT_EQ(rogue_cmd->stats().matched.load(), 0);

  const std::optional<int> leader_code = stop(leader);
  const std::optional<int> follower_code = stop(follower);
  const std::optional<int> vessel_code = stop(vessel);
  ASSERT_TRUE(leader_code && follower_code && vessel_code);
  EXPECT_EQ(*leader_code, 0) << leader.stderr_text();
  EXPECT_EQ(*follower_code, 0) << follower.stderr_text();
  EXPECT_EQ(*vessel_code, 0) << vessel.stderr_text();
  // The real follower counted the leader's reports and nothing else: every report it accepted
  // the leader sent, and it rejected none (the rogue's, had they come, would be accepted above
  // the leader's count or rejected as out of order, outliers, ...).
  const std::string flog = follower.stderr_text();
  const std::uint64_t sent = counter(leader.stderr_text(), "stopped reason=", "reports_sent");
  const std::uint64_t accepted = counter(flog, "stopped reason=", "reports_accepted");
  EXPECT_GT(accepted, 100U) << flog;
  EXPECT_LE(accepted, sent) << flog;
  for (const char* key :
       {"reports_invalid", "reports_unexpected_mmsi", "reports_duplicate", "reports_out_of_order",
        "reports_future", "reports_outlier", "reports_traffic"}) {
    EXPECT_EQ(counter(flog, "stopped reason=", key), 0U) << key << "\n" << flog;
  }
  // The vessel obeyed its follower only: no command from the rogue (other_follower, ...).
  const std::string vlog = vessel.stderr_text();
  EXPECT_EQ(counter(vlog, "stopped reason=", "commands_other_follower"), 0U) << vlog;
  EXPECT_EQ(counter(vlog, "stopped reason=", "commands_other_mmsi"), 0U) << vlog;
  std::cout << "control_reports_in_window=" << control_in_window << " rogue_samples=" << seq
            << " follower_reports_accepted=" << accepted << " leader_reports_sent=" << sent << '\n';
}

// Bad security files: the real alongside-leader and alongside-follower exit 1 at start, their
// stderr naming the file and the problem, and never run (insecure or otherwise).
TEST_F(SecurityDds, BadFilesRefusedAtStart) {
  struct Variant {
    std::string name;
    fs::path dir;                            // --security-dir
    std::string identity_leader;             // --identity for alongside-leader
    std::string identity_follower;           // --identity for alongside-follower
    std::vector<std::string> leader_must;    // substrings of the leader's stderr
    std::vector<std::string> follower_must;  // substrings of the follower's stderr
  };
  auto variant_dir = [&](const std::string& name) {
    const fs::path d = dir_ / ("pki_" + name);
    fs::copy(pki_, d, fs::copy_options::recursive);
    return d;
  };
  std::vector<Variant> variants;

  {  // Governance: the signed body says NONE where it said ENCRYPT.
    const fs::path d = variant_dir("governance");
    std::string g = slurp(d / "governance.p7s");
    replace_first(g, "<discovery_protection_kind>ENCRYPT<", "<discovery_protection_kind>NONE<");
    write_file(d / "governance.p7s", g);
    const std::string f = (d / "governance.p7s").string();
    variants.push_back({"governance", d, "leader", "follower", {f, "signature"}, {f, "signature"}});
  }
  {  // Permissions: the leader's and the follower's widened to every partition.
    const fs::path d = variant_dir("permissions");
    for (const char* id : {"leader", "follower"}) {
      const fs::path p = d / "identities" / id / "permissions.p7s";
      std::string text = slurp(p);
      replace_first(text, "<partition>mmsi.257000001</partition>", "<partition>*</partition>");
      write_file(p, text);
    }
    variants.push_back({"permissions",
                        d,
                        "leader",
                        "follower",
                        {(d / "identities/leader/permissions.p7s").string(), "signature"},
                        {(d / "identities/follower/permissions.p7s").string(), "signature"}});
  }
  {  // Expired and not-yet-valid certificates (and permissions), issued by the fleet's CA.
    const fs::path d = variant_dir("validity");
    ASSERT_NO_FATAL_FAILURE(
        make_pki({"issue", d.string(), "expired", "leader", "--mmsi", "257000001", "--start",
                  "20200101000000Z", "--end", "20210101000000Z"},
                 dir_ / "issue_expired"));
    ASSERT_NO_FATAL_FAILURE(make_pki({"issue", d.string(), "early", "leader", "--mmsi", "257000001",
                                      "--start", "20400101000000Z", "--end", "20410101000000Z"},
                                     dir_ / "issue_early"));
    const std::string expired = (d / "identities/expired/cert.pem").string();
    const std::string early = (d / "identities/early/cert.pem").string();
    variants.push_back(
        {"expired", d, "expired", "expired", {expired, "expired"}, {expired, "expired"}});
    variants.push_back({"not_yet_valid",
                        d,
                        "early",
                        "early",
                        {early, "not valid before"},
                        {early, "not valid before"}});
  }
  {  // Wrong CA: the other PKI's leader and follower certificates (with their own keys).
    const fs::path d = variant_dir("wrong_ca");
    for (const char* id : {"leader", "follower"}) {
      for (const char* f : {"cert.pem", "key.pem"}) {
        fs::copy_file(other_pki_ / "identities" / id / f, d / "identities" / id / f,
                      fs::copy_options::overwrite_existing);
      }
    }
    variants.push_back({"wrong_ca",
                        d,
                        "leader",
                        "follower",
                        {(d / "identities/leader/cert.pem").string(), "not issued by"},
                        {(d / "identities/follower/cert.pem").string(), "not issued by"}});
  }
  {  // A missing private key.
    const fs::path d = variant_dir("no_key");
    fs::remove(d / "identities/leader/key.pem");
    fs::remove(d / "identities/follower/key.pem");
    variants.push_back({"missing_key",
                        d,
                        "leader",
                        "follower",
                        {(d / "identities/leader/key.pem").string(), "missing"},
                        {(d / "identities/follower/key.pem").string(), "missing"}});
  }
  {  // No such security directory.
    const fs::path d = dir_ / "does_not_exist";
    variants.push_back(
        {"no_dir", d, "leader", "follower", {d.string(), "missing"}, {d.string(), "missing"}});
  }

  struct Run {
    std::string what;
    std::vector<std::string> must;
    std::unique_ptr<testing::Process> process;
  };
  std::vector<Run> runs;
  const std::int64_t epoch_ns = testing::epoch_ahead_ns(0.5);
  for (const Variant& v : variants) {
    runs.push_back({"leader/" + v.name, v.leader_must,
                    std::make_unique<testing::Process>(
                        fleet_argv(ALONGSIDE_LEADER_BIN, epoch_ns, v.dir, v.identity_leader),
                        dir_ / ("run_leader_" + v.name))});
    runs.push_back({"follower/" + v.name, v.follower_must,
                    std::make_unique<testing::Process>(
                        fleet_argv(ALONGSIDE_FOLLOWER_BIN, epoch_ns, v.dir, v.identity_follower),
                        dir_ / ("run_follower_" + v.name))});
  }
  // No security source at all (the environment has none either), and both at once.
  testing::FleetArgs plain("t3.3", testing::test_domain(), ALONGSIDE_PROFILES_FILE, kTimeScale,
                           epoch_ns, 0.0);
  for (const auto& [name, bin] :
       {std::pair<std::string, std::string>{"leader", ALONGSIDE_LEADER_BIN},
        {"follower", ALONGSIDE_FOLLOWER_BIN}}) {
    runs.push_back(
        {name + "/neither",
         {"no security directory"},
         std::make_unique<testing::Process>(plain(bin), dir_ / ("run_neither_" + name))});
    runs.push_back({name + "/both",
                    {"both insecure mode and security directory", pki_.string()},
                    std::make_unique<testing::Process>(
                        plain(bin, {"--security-dir", pki_.string(), "--insecure"}),
                        dir_ / ("run_both_" + name))});
  }

  for (Run& r : runs) {
    SCOPED_TRACE(r.what);
    const std::optional<int> code = r.process->wait(15s);
    ASSERT_TRUE(code.has_value()) << "still running 15 s after start\n" << r.process->stderr_text();
    const std::string err = r.process->stderr_text();
    EXPECT_EQ(*code, 1) << err;
    EXPECT_TRUE(contains(err, "dds start failed")) << err;
    for (const std::string& s : r.must)
      EXPECT_TRUE(contains(err, s)) << "no '" << s << "' in\n" << err;
    EXPECT_FALSE(contains(err, "dds security on")) << err;
    EXPECT_FALSE(contains(err, "status t_s=")) << err;
  }
}

// The default UNREP deployment, secured: alongside-fleet runs recorder, leader, vessel, follower
// and monitor with the test's PKI; every process says security is on and the follower holds its
// station. Without any security source, alongside-fleet --check names security_dir.
TEST_F(SecurityDds, SecureDefaultFleet) {
  std::string deployment = slurp(fs::path(ALONGSIDE_SOURCE_DIR) / "deploy/fleets/unrep.pbtxt");
  ASSERT_FALSE(deployment.empty());
  replace_first(deployment, "\ndomain: 0\n",
                "\ndomain: " + std::to_string(testing::test_domain()) + "\n");
  replace_first(deployment, "\nduration_s: 300\n", "\nduration_s: 60\n");
  replace_first(deployment, "\nprofiles: \"../qos/alongside_profiles.xml\"\n",
                std::string("\nprofiles: \"") + ALONGSIDE_PROFILES_FILE + "\"\n");
  ASSERT_TRUE(contains(deployment, "\ntime_scale: 10\n"));
  const fs::path file = dir_ / "unrep.pbtxt";
  write_file(file, deployment);
  const fs::path log_dir = dir_ / "logs";
  {
    testing::Process fleet({ALONGSIDE_FLEET_BIN, file.string(), "--security-dir", pki_.string(),
                            "--log-dir", log_dir.string()},
                           dir_ / "fleet");
    const std::optional<int> code = fleet.wait(90s);
    if (!code) stop(fleet);
    ASSERT_TRUE(code.has_value()) << "alongside-fleet did not finish within 90 s\n"
                                  << fleet.stderr_text();
    EXPECT_EQ(*code, 0) << fleet.stderr_text();
  }
  for (const char* name : {"recorder", "leader", "vessel", "follower", "monitor"}) {
    SCOPED_TRACE(name);
    const std::string log = slurp(log_dir / (std::string(name) + ".log"));
    EXPECT_TRUE(contains(log, "dds security on")) << log;
    EXPECT_FALSE(contains(log, "dds security OFF")) << log;
  }
  const std::string flog = slurp(log_dir / "follower.log");
  const std::optional<std::string> along = field_in_last(flog, "status t_s=", "along_error_m");
  const std::optional<std::string> across = field_in_last(flog, "status t_s=", "across_error_m");
  ASSERT_TRUE(along && across) << flog;
  EXPECT_LT(std::abs(std::stod(*along)), 0.1) << flog;
  EXPECT_LT(std::abs(std::stod(*across)), 0.1) << flog;
  EXPECT_GT(counter(flog, "stopped reason=", "reports_accepted"), 400U) << flog;

  // --check with no security source: the deployment's security_dir is an empty directory.
  const fs::path empty = dir_ / "empty_security";
  fs::create_directories(empty);
  std::string unsecured = deployment;
  replace_first(unsecured, "\nname: \"unrep\"\n",
                "\nname: \"unrep\"\nsecurity_dir: \"" + empty.string() + "\"\n");
  const fs::path file2 = dir_ / "unrep_empty_security.pbtxt";
  write_file(file2, unsecured);
  testing::Process check({ALONGSIDE_FLEET_BIN, file2.string(), "--check"}, dir_ / "check");
  const std::optional<int> code = check.wait(30s);
  ASSERT_TRUE(code.has_value()) << check.stderr_text();
  const std::string err = check.stderr_text() + check.stdout_text();
  EXPECT_NE(*code, 0) << err;
  EXPECT_TRUE(contains(err, "security_dir: " + empty.string() + " is not a security directory"))
      << err;
}

}  // namespace
}  // namespace alongside

namespace alongside {
namespace {

// Six secured participants at once (a leader and a vessel writing, four observers reading
// everything), round after round: every observer's readers must match every writer, and the
// writers every observer. Without the rejoin about one round in fifteen leaves one pair deaf
// for good; with it such a pair recovers within kStuckPeerAfter (+ grace) and the round passes.
TEST_F(SecurityDds, EveryPairMatches) {
  constexpr int kRounds = 12;
  constexpr int kObservers = 4;
  const dds::Partitions all{{"*"}};
  int slow_rounds = 0;
  double slowest_s = 0.0;
  for (int round = 0; round < kRounds; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    dds::Participant leader(secured(pki_, "leader"));
    dds::Participant vessel(secured(pki_, "vessel"));
    PositionWriter reports(leader, kPositionTopic, "position_report_writer",
                           dds::Partitions{{dds::ship_partition(kLeaderMmsi)}});
    StaticWriter leader_static(leader, "alongside/static_voyage_data", "static_voyage_data_writer",
                               dds::Partitions{{dds::ship_partition(kLeaderMmsi)}});
    StateWriter states(vessel, "alongside/own_ship_state", "own_ship_state_writer",
                       dds::Partitions{{dds::ship_partition(kVesselMmsi)}});
    StaticWriter vessel_static(vessel, "alongside/static_voyage_data", "static_voyage_data_writer",
                               dds::Partitions{{dds::ship_partition(kVesselMmsi)}});
    std::vector<std::unique_ptr<dds::Participant>> observers;
    std::vector<std::unique_ptr<PositionReader>> report_in;
    std::vector<std::unique_ptr<StateReader>> state_in;
    std::vector<std::unique_ptr<StaticReader>> static_in;
    for (int i = 0; i < kObservers; ++i) {
      observers.push_back(std::make_unique<dds::Participant>(secured(pki_, "observer")));
      report_in.push_back(std::make_unique<PositionReader>(*observers.back(), kPositionTopic,
                                                           "position_report_reader", all, 16));
      state_in.push_back(std::make_unique<StateReader>(
          *observers.back(), "alongside/own_ship_state", "own_ship_state_reader", all, 16));
      static_in.push_back(std::make_unique<StaticReader>(
          *observers.back(), "alongside/static_voyage_data", "static_voyage_data_reader", all, 16));
    }
    auto matched = [&] {
      for (int i = 0; i < kObservers; ++i) {
        if (report_in[i]->stats().matched.load() != 1 || state_in[i]->stats().matched.load() != 1 ||
            static_in[i]->stats().matched.load() != 2) {
          return false;
        }
      }
      return reports.stats().matched.load() == kObservers &&
             states.stats().matched.load() == kObservers &&
             leader_static.stats().matched.load() == kObservers &&
             vessel_static.stats().matched.load() == kObservers;
    };
    // Normally about 1 s; a stuck pair: kStuckPeerAfter + grace + the new handshake.
    const bool ok = testing::wait_until(matched, 45s);
    const double took_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::ostringstream counts;
    for (int i = 0; i < kObservers; ++i) {
      counts << " observer" << i << "(reports=" << report_in[i]->stats().matched.load()
             << " states=" << state_in[i]->stats().matched.load()
             << " static=" << static_in[i]->stats().matched.load() << ")";
    }
    ASSERT_TRUE(ok) << "round " << round << ": not every pair matched in 45 s:" << counts.str()
                    << " writers(reports=" << reports.stats().matched.load()
                    << " states=" << states.stats().matched.load()
                    << " leader_static=" << leader_static.stats().matched.load()
                    << " vessel_static=" << vessel_static.stats().matched.load() << ")";
    if (took_s > 5.0) ++slow_rounds;
    slowest_s = std::max(slowest_s, took_s);
  }
  std::cout << "rounds=" << kRounds << " rounds_over_5s=" << slow_rounds
            << " slowest_round_s=" << slowest_s << '\n';
}

}  // namespace
}  // namespace alongside
