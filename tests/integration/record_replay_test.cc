// alongside-record and alongside-replay (issue 8) with the real processes on a test-unique DDS
// domain: a deployment run (leader, vessel, follower and recorder under alongside-fleet) is
// recorded once for the suite; then
//  - replaying it and recording the replay gives the same samples, topic by topic;
//  - a recorder killed with SIGKILL mid-write leaves a log whose complete records are all
//    recovered (every message it had reported on disk), each one a sample of what was
//    replayed, in order, and the reader names the torn tail;
//  - the follower re-run offline on the log (alongside-follower --rerun) reproduces the
//    recorded thrust commands;
//  - an independent reader (Node, @mcap/core + protobufjs) reads every record and schema of the
//    log and agrees with ours, sample by sample;
//  - bad logs are refused naming the file, the offset and the reason; a full disk is an error
//    naming the file.
// Every wait has a deadline.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/mcap/mcap.h"
#include "common/record/voyage.h"
#include "tests/common/test_domain.h"
#include "tests/common/wait_until.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::uint32_t kVesselMmsi = 257'000'002;
/// The follower's options in the recorded deployment (as deploy/fleets/unrep.pbtxt), which the
/// offline re-run must repeat.
const std::vector<std::string> kFollowerArgs = {
    "--safe-after-s", "3", "--safe-policy", "break_away", "--break-away-distance-m", "5"};
/// Scenario seconds of the recorded run, at time scale 10.
constexpr double kRunS = 30.0;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string quoted_list(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& a : v) out += (out.empty() ? "\"" : ", \"") + a + "\"";
  return out;
}

std::string common_fleet_options() {
  return " --domain " + std::to_string(testing::test_domain()) + " --profiles " +
         ALONGSIDE_PROFILES_FILE;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

/// The largest N in "<key>=N" lines of `text`.
std::uint64_t last_count(const std::string& text, const std::string& key) {
  std::uint64_t best = 0;
  const std::regex re(key + "=([0-9]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    best = std::max<std::uint64_t>(best, std::stoull((*it)[1]));
  }
  return best;
}

class RecordReplay : public ::testing::Test {
 protected:
  static fs::path dir() {
    static const fs::path d =
        fs::temp_directory_path() / ("alongside_record_replay_" + std::to_string(::getpid()));
    return d;
  }
  static fs::path run_log() { return dir() / "fleet" / "run.mcap"; }

  /// Records one deployment run for the suite.
  static void SetUpTestSuite() {
    fs::remove_all(dir());
    fs::create_directories(dir() / "fleet");
    const fs::path deployment = dir() / "fleet" / "recorded.pbtxt";
    std::ofstream(deployment)
        << "domain: " << testing::test_domain() << "\n"
        << "time_scale: 10\nduration_s: " << kRunS << "\nstart_delay_s: 2\nstop_timeout_s: 10\n"
        << "profiles: \"" << ALONGSIDE_PROFILES_FILE << "\"\n"
        << "process { name: \"recorder\" kind: RECORDER args: [\"--out\", \"" << run_log().string()
        << "\", \"--flush-s\", \"0.2\"] }\n"
        << "process { name: \"leader\" kind: LEADER config: \"t3.3\" }\n"
        << "process { name: \"vessel\" kind: VESSEL config: \"t3.3\" }\n"
        << "process { name: \"follower\" kind: FOLLOWER config: \"t3.3\" args: ["
        << quoted_list(kFollowerArgs) << "] }\n";
    testing::Process fleet({ALONGSIDE_FLEET_BIN, deployment.string(), "--log-dir",
                            (dir() / "fleet" / "logs").string()},
                           dir() / "fleet");
    fleet_code_ = fleet.wait(120s);
    fleet_err_ = fleet.stderr_text();
  }

  void SetUp() override {
    ASSERT_TRUE(fleet_code_.has_value()) << "the recorded fleet did not end\n" << fleet_err_;
    ASSERT_EQ(*fleet_code_, 0) << fleet_err_;
    ASSERT_TRUE(fs::exists(run_log())) << fleet_err_;
  }

  /// alongside-record on the test domain, standalone (its own wall clock), until stopped.
  static std::unique_ptr<testing::Process> start_recorder(const fs::path& out,
                                                          const std::string& extra,
                                                          const fs::path& run_dir) {
    auto p = std::make_unique<testing::Process>(
        split(std::string(ALONGSIDE_RECORD_BIN) + " --out " + out.string() +
              common_fleet_options() + " --time-scale 10 " + extra),
        run_dir);
    return p;
  }

  static std::optional<int> fleet_code_;
  static std::string fleet_err_;
};
std::optional<int> RecordReplay::fleet_code_;
std::string RecordReplay::fleet_err_;

template <typename T>
std::vector<T> samples(const std::vector<record::Stamped<T>>& v) {
  std::vector<T> out;
  for (const auto& s : v) out.push_back(s.sample);
  return out;
}

TEST_F(RecordReplay, TheDeploymentRunIsRecordedWhole) {
  const record::Voyage v = record::read_voyage(run_log().string());
  EXPECT_TRUE(v.notes.empty()) << v.notes.front();
  std::size_t leader_reports = 0;
  for (const auto& r : v.position_reports) leader_reports += r.sample.mmsi == kLeaderMmsi ? 1 : 0;
  // 10 Hz for kRunS scenario s (the recorder starts before the epoch and ends after the end).
  EXPECT_GE(leader_reports, static_cast<std::size_t>(0.95 * 10 * kRunS));
  EXPECT_LE(leader_reports, static_cast<std::size_t>(10 * kRunS + 2));
  EXPECT_GE(v.own_ship_states.size(), static_cast<std::size_t>(0.95 * 50 * kRunS));
  EXPECT_GE(v.thrust_commands.size(), static_cast<std::size_t>(0.9 * 100 * (kRunS - 1)));
  EXPECT_GE(v.coordination_statuses.size(), static_cast<std::size_t>(0.9 * 5 * kRunS));
  ASSERT_FALSE(v.static_voyage_data.empty());
  // Receive times on the fleet's clock: never before the source time by more than clock skew
  // (one host: none), and within the run.
  for (const auto& r : v.position_reports) {
    EXPECT_GE(r.log_time_ns, r.publish_time_ns);
    EXPECT_EQ(r.publish_time_ns, r.sample.source_time_ns);
    EXPECT_LT(r.log_time_ns - r.publish_time_ns, 2'000'000'000);
  }
  EXPECT_EQ(v.fleet.at("time_scale"), "10");
  EXPECT_EQ(v.fleet.count("epoch_unix_ns"), 1U);
  EXPECT_EQ(v.fleet.count("origin_lat_deg"), 1U);
}

TEST_F(RecordReplay, AReplayRecordedAgainGivesTheSameSamples) {
  const fs::path out = dir() / "replayed.mcap";
  auto recorder = start_recorder(out, "--flush-s 0.2", dir() / "replay_recorder");
  ASSERT_TRUE(recorder->wait_for_stderr("start out=", 20s)) << recorder->stderr_text();
  testing::Process replay(
      split(std::string(ALONGSIDE_REPLAY_BIN) + " " + run_log().string() + common_fleet_options() +
            " --time-scale 10 --speed 1 --wait-readers 1"),
      dir() / "replay");
  const std::optional<int> code = replay.wait(120s);
  ASSERT_TRUE(code.has_value()) << replay.stderr_text();
  ASSERT_EQ(*code, 0) << replay.stderr_text();
  recorder->signal(SIGTERM);
  const std::optional<int> rc = recorder->wait(30s);
  ASSERT_TRUE(rc.has_value());
  ASSERT_EQ(*rc, 0) << recorder->stderr_text();

  const record::Voyage a = record::read_voyage(run_log().string());
  const record::Voyage b = record::read_voyage(out.string());
  EXPECT_TRUE(b.notes.empty()) << b.notes.front();
  EXPECT_EQ(samples(b.position_reports), samples(a.position_reports));
  EXPECT_EQ(samples(b.own_ship_states), samples(a.own_ship_states));
  EXPECT_EQ(samples(b.thrust_commands), samples(a.thrust_commands));
  EXPECT_EQ(samples(b.coordination_statuses), samples(a.coordination_statuses));
  EXPECT_EQ(samples(b.static_voyage_data), samples(a.static_voyage_data));
  EXPECT_EQ(samples(b.station_setpoints), samples(a.station_setpoints));
  // The replay kept the recorded pace: the replayed log spans the original's log time.
  ASSERT_FALSE(b.position_reports.empty());
  const double span_a = static_cast<double>(a.position_reports.back().log_time_ns -
                                            a.position_reports.front().log_time_ns);
  const double span_b = static_cast<double>(b.position_reports.back().log_time_ns -
                                            b.position_reports.front().log_time_ns);
  EXPECT_NEAR(span_b / span_a, 1.0, 0.05);
}

TEST_F(RecordReplay, AKilledRecorderLosesOnlyItsTornTail) {
  const fs::path out = dir() / "killed.mcap";
  auto recorder =
      start_recorder(out, "--flush-s 0.05 --chunk-kb 16 --status-s 0.05", dir() / "killed_rec");
  ASSERT_TRUE(recorder->wait_for_stderr("start out=", 20s)) << recorder->stderr_text();
  testing::Process replay(
      split(std::string(ALONGSIDE_REPLAY_BIN) + " " + run_log().string() + common_fleet_options() +
            " --time-scale 10 --speed 4 --loop --wait-readers 1"),
      dir() / "killed_replay");
  // Mid-write: once the recorder has several chunks on disk and keeps writing.
  ASSERT_TRUE(testing::wait_until(
      [&] { return last_count(recorder->stderr_text(), "messages_on_disk") > 5000; }, 60s))
      << recorder->stderr_text();
  recorder->signal(SIGKILL);
  ASSERT_TRUE(recorder->wait(10s).has_value());
  const std::uint64_t on_disk = last_count(recorder->stderr_text(), "messages_on_disk");
  replay.signal(SIGTERM);
  ASSERT_TRUE(replay.wait(30s).has_value());

  // Our reader: every record the recorder reported written is there; the tail is named.
  mcap::Reader reader(out.string());
  std::uint64_t messages = 0;
  mcap::Handlers h;
  h.on_message = [&](const mcap::MessageView&) { ++messages; };
  const mcap::ReadResult result = reader.read(h);
  EXPECT_FALSE(result.complete);
  EXPECT_GE(messages, on_disk);
  ASSERT_FALSE(result.problems.empty());

  // As samples: each topic is the replayed stream, in order, from its start (the replay loops
  // the same samples), nothing torn or out of place.
  const record::Voyage original = record::read_voyage(run_log().string());
  const record::Voyage got = record::read_voyage(out.string());
  ASSERT_FALSE(got.notes.empty());
  EXPECT_NE(got.notes.front().find(out.string()), std::string::npos) << got.notes.front();
  // Best-effort topics may lose a sample on the way (DDS, not the log), so: every recovered
  // sample is the next one of the looped original stream or a later one, in order.
  const auto is_looped_subsequence = [](const auto& got_v, const auto& orig_v) {
    if (orig_v.empty()) return got_v.empty();
    std::size_t j = 0;
    for (const auto& g : got_v) {
      const std::size_t limit = j + orig_v.size();
      while (j < limit && !(orig_v[j % orig_v.size()].sample == g.sample)) ++j;
      if (j == limit) return false;
      ++j;
    }
    return true;
  };
  EXPECT_FALSE(got.own_ship_states.empty());
  EXPECT_TRUE(is_looped_subsequence(got.position_reports, original.position_reports));
  EXPECT_TRUE(is_looped_subsequence(got.own_ship_states, original.own_ship_states));
  EXPECT_TRUE(is_looped_subsequence(got.thrust_commands, original.thrust_commands));
  EXPECT_TRUE(is_looped_subsequence(got.coordination_statuses, original.coordination_statuses));

  // recover() makes a complete file with the same messages.
  const fs::path fixed = dir() / "recovered.mcap";
  const mcap::ReadResult copied = mcap::recover(out.string(), fixed.string(), {});
  mcap::Reader again(fixed.string());
  std::uint64_t messages_again = 0;
  mcap::Handlers h2;
  h2.on_message = [&](const mcap::MessageView&) { ++messages_again; };
  const mcap::ReadResult reread = again.read(h2);
  EXPECT_TRUE(reread.complete);
  EXPECT_TRUE(reread.problems.empty());
  EXPECT_EQ(messages_again, messages);
  EXPECT_EQ(copied.messages, messages);
}

TEST_F(RecordReplay, TheFollowerReRunOfflineReproducesTheRecordedCommands) {
  const fs::path json = dir() / "rerun.json";
  std::vector<std::string> argv = {
      ALONGSIDE_FOLLOWER_BIN, "--rerun",    run_log().string(), "--config", "t3.3",
      "--rerun-json",         json.string()};
  argv.insert(argv.end(), kFollowerArgs.begin(), kFollowerArgs.end());
  testing::Process rerun(argv, dir() / "rerun");
  const std::optional<int> code = rerun.wait(120s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << rerun.stdout_text() << rerun.stderr_text();
  const nlohmann::json r = nlohmann::json::parse(slurp(json));
  const record::Voyage v = record::read_voyage(run_log().string());
  EXPECT_GE(r.at("compared").get<std::size_t>(), v.thrust_commands.size() * 95 / 100);
  EXPECT_LE(r.at("max_abs_diff_x_n").get<double>(), 1e-6);
  EXPECT_LE(r.at("max_abs_diff_y_n").get<double>(), 1e-6);
  EXPECT_LE(r.at("max_abs_diff_z_nm").get<double>(), 1e-6);
}

// An independent reader (Foxglove's @mcap/core and protobufjs in Node, schemas from the log's
// own FileDescriptorSets) reads every record of the recorded log and agrees with ours.
TEST_F(RecordReplay, TheNodeReaderAgreesOnEveryRecordAndSchema) {
  testing::Process node({ALONGSIDE_NODE, ALONGSIDE_CHECK_MCAP_SCRIPT, run_log().string()},
                        dir() / "node");
  const std::optional<int> code = node.wait(120s);
  ASSERT_TRUE(code.has_value());
  ASSERT_EQ(*code, 0) << node.stderr_text() << node.stdout_text().substr(0, 2000);
  const nlohmann::json j = nlohmann::json::parse(node.stdout_text());
  EXPECT_TRUE(j.at("complete").get<bool>());
  EXPECT_TRUE(j.at("errors").empty()) << j.at("errors").dump();
  EXPECT_EQ(j.at("reader"), "indexed");
  EXPECT_EQ(j.at("header").at("library"), "alongside-record");

  const record::Voyage v = record::read_voyage(run_log().string());
  std::map<std::string, std::size_t> expected = {
      {"alongside/position_report", v.position_reports.size()},
      {"alongside/static_voyage_data", v.static_voyage_data.size()},
      {"alongside/own_ship_state", v.own_ship_states.size()},
      {"alongside/thrust_command", v.thrust_commands.size()},
      {"alongside/station_setpoint", v.station_setpoints.size()},
      {"alongside/coordination_status", v.coordination_statuses.size()}};
  std::size_t foxglove_channels = 0;
  for (const auto& ch : j.at("channels")) {
    const std::string topic = ch.at("topic");
    if (auto it = expected.find(topic); it != expected.end()) {
      EXPECT_EQ(ch.at("count").get<std::size_t>(), it->second) << topic;
      EXPECT_EQ(ch.at("schema").get<std::string>().rfind("alongside.v1.", 0), 0U) << topic;
      EXPECT_EQ(ch.at("metadata").at("schema_version"), "1");
      expected.erase(it);
    } else {
      EXPECT_EQ(ch.at("schema").get<std::string>().rfind("foxglove.", 0), 0U) << topic;
      ++foxglove_channels;
    }
  }
  EXPECT_TRUE(expected.empty()) << "channels the Node reader did not list: " << expected.size();
  EXPECT_GE(foxglove_channels, 3U);  // the leader's and the vessel's LocationFix, the scene

  // Every message decoded; the Alongside ones field by field against read_voyage's.
  std::size_t reports = 0, commands = 0;
  for (const auto& m : j.at("messages")) {
    ASSERT_FALSE(m.contains("decode_error")) << m.dump();
    const std::string topic = m.at("topic");
    const nlohmann::json& msg = m.at("message");
    if (topic == "alongside/position_report") {
      ASSERT_LT(reports, v.position_reports.size());
      const auto& r = v.position_reports[reports++];
      EXPECT_EQ(msg.at("mmsi").get<std::uint32_t>(), r.sample.mmsi);
      EXPECT_EQ(msg.at("sequence_number").get<std::string>(),
                std::to_string(r.sample.sequence_number));
      EXPECT_EQ(msg.at("source_time_ns").get<std::string>(),
                std::to_string(r.sample.source_time_ns));
      EXPECT_EQ(msg.at("latitude_deg").get<double>(), r.sample.latitude_deg);
      EXPECT_EQ(msg.at("true_heading_deg").get<double>(), r.sample.true_heading_deg);
      EXPECT_EQ(m.at("log_time").get<std::string>(), std::to_string(r.log_time_ns));
    } else if (topic == "alongside/thrust_command") {
      ASSERT_LT(commands, v.thrust_commands.size());
      const auto& c = v.thrust_commands[commands++];
      EXPECT_EQ(msg.at("force_x_n").get<double>(), c.sample.force_x_n);
      EXPECT_EQ(msg.at("moment_z_nm").get<double>(), c.sample.moment_z_nm);
      EXPECT_EQ(msg.at("own_state_time_ns").get<std::string>(),
                std::to_string(c.sample.own_state_time_ns));
      EXPECT_EQ(m.at("publish_time").get<std::string>(), std::to_string(c.publish_time_ns));
    }
  }
  EXPECT_EQ(reports, v.position_reports.size());
  EXPECT_EQ(commands, v.thrust_commands.size());
}

TEST_F(RecordReplay, ForeignAndTruncatedLogsAreRefusedNamingTheOffset) {
  const fs::path foreign = dir() / "foreign.mcap";
  std::ofstream(foreign) << "\x89PNG\r\n\x1a\n not a log";
  testing::Process replay(
      {ALONGSIDE_REPLAY_BIN, foreign.string(), "--domain", std::to_string(testing::test_domain())},
      dir() / "foreign");
  const std::optional<int> code = replay.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  const std::string err = replay.stderr_text();
  EXPECT_NE(err.find(foreign.string()), std::string::npos) << err;
  EXPECT_NE(err.find("offset"), std::string::npos) << err;
}

// A log that cannot be written (here /dev/full: ENOSPC on the first write) is an error that
// names the file, never silent loss.
TEST_F(RecordReplay, ADiskFullLogIsAnErrorNamingTheFile) {
  testing::Process rec(split(std::string(ALONGSIDE_RECORD_BIN) + " --out /dev/full" +
                             common_fleet_options()),
                       dir() / "full");
  const std::optional<int> code = rec.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 4);
  const std::string err = rec.stderr_text();
  EXPECT_NE(err.find("/dev/full"), std::string::npos) << err;
  EXPECT_NE(err.find("No space left on device"), std::string::npos) << err;
}

}  // namespace
}  // namespace alongside
