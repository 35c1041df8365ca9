// alongside-follower --rerun on a real MCAP log (issue 8): the live follower's voyage
// (live_follower.h) written with the MCAP writer (common/mcap) and the Alongside codecs
// (common/record/topic_codec.h) as alongside-record lays it out, read back with
// record::read_voyage, re-run by follower::rerun and by the alongside-follower binary.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "common/dds/adapter.h"
#include "common/mcap/mcap.h"
#include "common/record/topic_codec.h"
#include "common/record/voyage.h"
#include "services/follower/rerun.h"
#include "tests/unit/follower/live_follower.h"

#ifndef ALONGSIDE_FOLLOWER_BIN
#error "ALONGSIDE_FOLLOWER_BIN: the alongside-follower under test"
#endif

namespace alongside::follower {
namespace {

using namespace live;  // NOLINT(google-build-using-namespace): the tests' own harness

std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("alongside_rerun_log_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes every sample of `v` as alongside-record does: one protobuf channel per topic (schema
/// = record::descriptor_set), log_time / publish_time from the Stamped, the fleet metadata.
void write_log(const record::Voyage& v, const std::string& path) {
  mcap::Writer w(path, mcap::WriterOptions{});
  std::map<record::Topic, std::uint16_t> channel;
  std::map<record::Topic, std::uint32_t> sequence;
  for (const record::TopicInfo& t : record::topics()) {
    const std::uint16_t schema =
        w.add_schema(t.proto_name, "protobuf", record::descriptor_set(t.topic));
    channel[t.topic] = w.add_channel(schema, t.dds_topic, "protobuf",
                                     {{"schema_version", std::to_string(record::kSchemaVersion)},
                                      {"dds_topic", std::string(t.dds_topic)}});
  }
  w.add_metadata("alongside.fleet", {{"origin_lat_deg", "63.45"},
                                     {"origin_lon_deg", "10.38"},
                                     {"time_scale", "1"},
                                     {"epoch_unix_ns", std::to_string(kEpochNs)}});
  // In log order across the topics, as the recorder's one writer thread would.
  struct Entry {
    std::int64_t log_ns, publish_ns;
    record::Topic topic;
    std::string data;
  };
  std::vector<Entry> all;
  const auto add = [&all](record::Topic t, const auto& stamped, const auto& proto) {
    all.push_back({stamped.log_time_ns, stamped.publish_time_ns, t, proto.SerializeAsString()});
  };
  for (const auto& s : v.position_reports) {
    add(record::Topic::kPositionReport, s, record::to_proto(dds::to_dds(s.sample)));
  }
  for (const auto& s : v.own_ship_states) {
    add(record::Topic::kOwnShipState, s, record::to_proto(dds::to_dds(s.sample)));
  }
  for (const auto& s : v.thrust_commands) {
    add(record::Topic::kThrustCommand, s, record::to_proto(dds::to_dds(s.sample)));
  }
  for (const auto& s : v.station_setpoints) {
    add(record::Topic::kStationSetpoint, s, record::to_proto(dds::to_dds(s.sample)));
  }
  for (const auto& s : v.coordination_statuses) {
    add(record::Topic::kCoordinationStatus, s, record::to_proto(dds::to_dds(s.sample)));
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const Entry& a, const Entry& b) { return a.log_ns < b.log_ns; });
  for (const Entry& e : all) {
    w.write(channel[e.topic], sequence[e.topic]++, static_cast<std::uint64_t>(e.log_ns),
            static_cast<std::uint64_t>(e.publish_ns), e.data);
  }
  w.close();
}

/// Runs alongside-follower with `args`, stdout to `out`; its exit code (-1: not exited).
int run_follower(const std::string& args, const std::filesystem::path& out) {
  const std::string cmd = std::string(ALONGSIDE_FOLLOWER_BIN) + " " + args + " >" + out.string() +
                          " 2>" + out.string() + ".err";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string text_of(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RerunLog, ALogReadBackReRunsExactlyInProcessAndThroughTheBinary) {
  const FollowerConfig config = base_config();
  LiveOptions opt;
  opt.duration_s = 40.0;
  opt.drop_reports = std::pair{15.0, 18.0};
  ais::StationSetpoint sp;
  sp.vessel_mmsi = kIds.vessel_mmsi;
  sp.leader_mmsi = kIds.leader_mmsi;
  sp.sequence_number = 1;
  sp.action = ais::StationAction::kSetStation;
  sp.distance_m = config.setup.reference.distance_m * 1.5;
  sp.bearing_rad = config.setup.reference.bearing_rad;
  sp.heading_offset_rad = config.setup.reference.heading_offset_rad;
  opt.setpoints = {{25.0, sp}};
  const LiveRun live = run_live(config, opt);
  ASSERT_EQ(live.setpoints_applied, 1U);

  const std::filesystem::path dir = scratch("exact");
  const std::string log = (dir / "voyage.mcap").string();
  write_log(live.voyage, log);
  const record::Voyage back = record::read_voyage(log);
  ASSERT_EQ(back.thrust_commands.size(), live.voyage.thrust_commands.size());
  ASSERT_EQ(back.position_reports.size(), live.voyage.position_reports.size());
  EXPECT_TRUE(back.notes.empty()) << back.notes.front();
  EXPECT_EQ(back.fleet.at("origin_lat_deg"), "63.45");

  const RerunResult r = rerun(back, config, 0.0);
  EXPECT_EQ(r.compared, live.commands);
  EXPECT_EQ(r.max_abs_diff_x_n, 0.0);
  EXPECT_EQ(r.max_abs_diff_y_n, 0.0);
  EXPECT_EQ(r.max_abs_diff_z_nm, 0.0);
  EXPECT_EQ(r.mode_mismatches, 0U);
  EXPECT_EQ(r.setpoints_applied, 1U);
  EXPECT_TRUE(r.within_tolerance()) << rerun_table(r);

  // The binary with the live run's options (the defaults: t5.1, the test MMSIs and origin).
  const std::filesystem::path json = dir / "rerun.json";
  EXPECT_EQ(run_follower("--rerun " + log + " --rerun-tolerance-n 0 --rerun-json " + json.string(),
                         dir / "stdout.txt"),
            0)
      << text_of(dir / "stdout.txt") << text_of(dir / "stdout.txt.err");
  EXPECT_NE(text_of(dir / "stdout.txt").find("result: within tolerance"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(text_of(json));
  EXPECT_TRUE(j.at("within_tolerance").get<bool>());
  EXPECT_EQ(j.at("compared").get<std::size_t>(), live.commands);
  EXPECT_EQ(j.at("max_abs_diff_x_n").get<double>(), 0.0);

  // Another option than the live run's (a held leader between reports): exit 3, named.
  EXPECT_EQ(
      run_follower("--rerun " + log + " --between-samples hold --rerun-json -", dir / "hold.txt"),
      3)
      << text_of(dir / "hold.txt.err");
  EXPECT_NE(text_of(dir / "hold.txt.err").find("NOT within tolerance"), std::string::npos);
  const nlohmann::json hold = nlohmann::json::parse(text_of(dir / "hold.txt"));  // JSON only
  EXPECT_FALSE(hold.at("within_tolerance").get<bool>());
  EXPECT_TRUE(hold.at("first_divergence_sequence").is_number());
}

TEST(RerunLog, AMissingOrForeignLogExitsOneNamingTheFile) {
  const std::filesystem::path dir = scratch("bad");
  EXPECT_EQ(run_follower("--rerun " + (dir / "absent.mcap").string(), dir / "absent.txt"), 1);
  EXPECT_NE(text_of(dir / "absent.txt.err").find("absent"), std::string::npos);
  { std::ofstream(dir / "text.mcap") << "not a log\n"; }
  EXPECT_EQ(run_follower("--rerun " + (dir / "text.mcap").string(), dir / "text.txt"), 1);
  EXPECT_NE(text_of(dir / "text.txt.err").find("not an MCAP file"), std::string::npos)
      << text_of(dir / "text.txt.err");
}

}  // namespace
}  // namespace alongside::follower
