// alongside-record's core (services/record/recorder.h) and alongside-replay's
// (services/replay/replay_core.h), without DDS: samples through the Recorder into a real MCAP
// file, read back with our reader and record::read_voyage; the replay's timeline, filters
// and shifts on a voyage.

#include "services/record/recorder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <thread>

#include "common/ais/local_ned_frame.h"
#include "common/dds/adapter.h"
#include "common/mcap/mcap.h"
#include "common/record/topic_codec.h"
#include "common/record/voyage.h"
#include "foxglove/LocationFix.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "services/replay/replay_core.h"

namespace alongside {
namespace {

namespace fs = std::filesystem;

constexpr std::uint32_t kLeader = 257'000'001;
constexpr std::uint32_t kVessel = 257'000'002;
constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;

fs::path temp_file(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("alongside_recorder_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

ais::PositionReport report(std::uint32_t mmsi, std::uint64_t seq, std::int64_t t_ns) {
  ais::PositionReport r;
  r.mmsi = mmsi;
  r.sequence_number = seq;
  r.source_time_ns = t_ns;
  r.latitude_deg = 63.45 + 1e-5 * static_cast<double>(seq);
  r.longitude_deg = 10.38;
  r.true_heading_deg = 90.0;
  r.cog_deg = 90.0;
  r.sog_kn = 5.0;
  return r;
}

ais::ThrustCommand command(std::uint64_t seq, std::int64_t t_ns) {
  ais::ThrustCommand c;
  c.vessel_mmsi = kVessel;
  c.follower_id = 3;
  c.sequence_number = seq;
  c.source_time_ns = t_ns;
  c.valid_for_ns = 30'000'000;
  c.leader_report_time_ns = t_ns - 5'000'000;
  c.own_state_time_ns = t_ns - 1'000'000;
  c.force_x_n = 1.5 * static_cast<double>(seq);
  c.force_y_n = -2.0;
  c.moment_z_nm = 0.25;
  return c;
}

ais::CoordinationStatus status(std::uint64_t seq, std::int64_t t_ns) {
  ais::CoordinationStatus s;
  s.vessel_mmsi = kVessel;
  s.leader_mmsi = kLeader;
  s.follower_id = 3;
  s.sequence_number = seq;
  s.source_time_ns = t_ns;
  s.mode = ais::CoordinationMode::kCoordinating;
  s.along_error_m = 0.1;
  return s;
}

std::map<std::string, std::string> fleet_metadata() {
  return {{"epoch_unix_ns", std::to_string(kT0)},
          {"time_scale", "1"},
          {"origin_lat_deg", "63.45"},
          {"origin_lon_deg", "10.38"}};
}

struct Channels {
  std::map<std::uint16_t, mcap::Channel> by_id;
  std::map<std::uint16_t, mcap::Schema> schemas;
  std::map<std::string, std::vector<std::string>> messages_by_topic;
};

Channels read_all(const fs::path& file) {
  Channels c;
  mcap::Reader reader(file.string());
  mcap::Handlers h;
  h.on_schema = [&](const mcap::Schema& s) { c.schemas[s.id] = s; };
  h.on_channel = [&](const mcap::Channel& ch) { c.by_id[ch.id] = ch; };
  h.on_message = [&](const mcap::MessageView& m) {
    c.messages_by_topic[c.by_id.at(m.channel_id).topic].emplace_back(m.data);
  };
  const mcap::ReadResult r = reader.read(h);
  EXPECT_TRUE(r.complete);
  EXPECT_TRUE(r.problems.empty());
  return c;
}

TEST(Recorder, WritesEveryTopicWithItsSchemaAndTimes) {
  const fs::path file = temp_file("all.mcap");
  const ais::LocalNedFrame frame(ais::GeoPoint{63.45, 10.38});
  {
    recorder::SinkOf<mcap::Writer> sink(file.string(), mcap::WriterOptions{});
    recorder::Recorder rec(sink, frame, {}, fleet_metadata());
    for (std::uint64_t k = 0; k < 20; ++k) {
      const std::int64_t t = kT0 + static_cast<std::int64_t>(k) * 100'000'000;
      rec.on_sample(dds::to_dds(report(kLeader, k, t)), t + 2'000'000);
      rec.on_sample(dds::to_dds(command(k, t)), t + 1'000'000);
      rec.on_sample(dds::to_dds(status(k, t)), t + 3'000'000);
    }
    EXPECT_EQ(rec.drain(), 60U);
    const recorder::Counts c = rec.counts();
    EXPECT_EQ(c.topics.at(record::Topic::kPositionReport).written, 20U);
    EXPECT_EQ(c.topics.at(record::Topic::kThrustCommand).written, 20U);
    EXPECT_EQ(c.location_fixes, 20U);
    // 2 s of log time at 2 Hz: a scene at the first sample and every 0.5 s after.
    EXPECT_GE(c.scene_updates, 4U);
    EXPECT_LE(c.scene_updates, 5U);
    sink.close();
  }

  const Channels ch = read_all(file);
  std::set<std::string> topics;
  for (const auto& [id, c] : ch.by_id) {
    topics.insert(c.topic);
    const mcap::Schema& s = ch.schemas.at(c.schema_id);
    EXPECT_EQ(s.encoding, "protobuf");
    EXPECT_EQ(c.message_encoding, "protobuf");
    if (c.topic.rfind("alongside/", 0) == 0) {
      const std::optional<record::Topic> t = record::topic_by_dds_name(c.topic);
      ASSERT_TRUE(t.has_value()) << c.topic;
      EXPECT_EQ(s.name, record::topic_info(*t).proto_name);
      EXPECT_EQ(c.metadata.at("schema_version"), std::to_string(record::kSchemaVersion));
    }
  }
  for (const record::TopicInfo& t : record::topics()) {
    EXPECT_EQ(topics.count(std::string(t.dds_topic)), 1U) << t.dds_topic;
  }
  EXPECT_EQ(topics.count("/alongside/location/257000001"), 1U);
  EXPECT_EQ(topics.count("/alongside/scene"), 1U);

  // The LocationFix carries the report's position; the scene names the leader by role.
  foxglove::LocationFix fix;
  ASSERT_TRUE(fix.ParseFromString(ch.messages_by_topic.at("/alongside/location/257000001").at(3)));
  EXPECT_NEAR(fix.latitude(), 63.45 + 3e-5, 1e-12);
  EXPECT_NEAR(fix.longitude(), 10.38, 1e-12);
  foxglove::SceneUpdate scene;
  ASSERT_TRUE(scene.ParseFromString(ch.messages_by_topic.at("/alongside/scene").back()));
  ASSERT_EQ(scene.entities_size(), 1);
  EXPECT_NE(scene.entities(0).id().find("257000001"), std::string::npos);

  // Typed read-back: every sample as written, with its receive and source time.
  const record::Voyage v = record::read_voyage(file.string());
  EXPECT_TRUE(v.notes.empty()) << v.notes.front();
  ASSERT_EQ(v.thrust_commands.size(), 20U);
  for (std::uint64_t k = 0; k < 20; ++k) {
    const std::int64_t t = kT0 + static_cast<std::int64_t>(k) * 100'000'000;
    EXPECT_EQ(v.thrust_commands[k].sample, command(k, t));
    EXPECT_EQ(v.thrust_commands[k].log_time_ns, t + 1'000'000);
    EXPECT_EQ(v.thrust_commands[k].publish_time_ns, t);
    EXPECT_EQ(v.position_reports[k].sample, report(kLeader, k, t));
  }
  EXPECT_EQ(v.fleet.at("origin_lat_deg"), "63.45");
  EXPECT_EQ(v.fleet.at("schema_version"), std::to_string(record::kSchemaVersion));
}

TEST(Recorder, RecordsOnlyTheChosenTopicsAndCountsWhatTheQueueCouldNotHold) {
  const fs::path file = temp_file("chosen.mcap");
  const ais::LocalNedFrame frame(ais::GeoPoint{63.45, 10.38});
  recorder::SinkOf<mcap::Writer> sink(file.string(), mcap::WriterOptions{});
  recorder::Options o;
  o.topics = {record::Topic::kThrustCommand};
  o.foxglove = false;
  o.queue_limit = 5;
  recorder::Recorder rec(sink, frame, o, fleet_metadata());
  for (std::uint64_t k = 0; k < 8; ++k) {
    rec.on_sample(dds::to_dds(command(k, kT0)), kT0);
    rec.on_sample(dds::to_dds(report(kLeader, k, kT0)), kT0);  // not chosen: ignored
  }
  const recorder::Counts before = rec.counts();
  EXPECT_EQ(before.topics.at(record::Topic::kThrustCommand).received, 8U);
  EXPECT_EQ(before.topics.at(record::Topic::kThrustCommand).dropped, 3U);
  EXPECT_EQ(before.topics.count(record::Topic::kPositionReport), 0U);
  EXPECT_EQ(rec.drain(), 5U);
  sink.close();
  const Channels ch = read_all(file);
  ASSERT_EQ(ch.by_id.size(), 1U);
  EXPECT_EQ(ch.by_id.begin()->second.topic, "alongside/thrust_command");
  EXPECT_EQ(ch.messages_by_topic.at("alongside/thrust_command").size(), 5U);
}

TEST(Recorder, ListenerThreadsAndTheWriterThreadLoseNothing) {
  const fs::path file = temp_file("threads.mcap");
  const ais::LocalNedFrame frame(ais::GeoPoint{63.45, 10.38});
  recorder::SinkOf<mcap::Writer> sink(file.string(), mcap::WriterOptions{});
  recorder::Recorder rec(sink, frame, {}, fleet_metadata());
  constexpr int kPerThread = 5000;
  std::atomic<bool> done{false};
  std::size_t written = 0;
  std::thread writer([&] {
    while (!done.load()) written += rec.drain();
    written += rec.drain();
  });
  std::vector<std::thread> listeners;
  for (std::uint32_t th = 0; th < 3; ++th) {
    listeners.emplace_back([&rec, th] {
      for (int k = 0; k < kPerThread; ++k) {
        rec.on_sample(
            dds::to_dds(report(kLeader + 10 + th, static_cast<std::uint64_t>(k), kT0 + k)),
            kT0 + k);
      }
    });
  }
  for (auto& t : listeners) t.join();
  done = true;
  writer.join();
  sink.close();
  EXPECT_EQ(written, 3U * kPerThread);
  const record::Voyage v = record::read_voyage(file.string());
  EXPECT_EQ(v.position_reports.size(), 3U * kPerThread);
  // Per ship, in the order its thread handed them over.
  std::map<std::uint32_t, std::uint64_t> next;
  for (const auto& r : v.position_reports) {
    EXPECT_EQ(r.sample.sequence_number, next[r.sample.mmsi]++);
  }
}

record::Voyage small_voyage() {
  record::Voyage v;
  for (std::uint64_t k = 0; k < 5; ++k) {
    const std::int64_t t = kT0 + static_cast<std::int64_t>(k) * 1'000'000'000;
    v.position_reports.push_back({t + 10, t, report(kLeader, k, t)});
    v.position_reports.push_back({t + 20, t, report(999'000'001, k, t)});
    v.thrust_commands.push_back({t + 10, t, command(k, t)});
  }
  return v;
}

TEST(ReplayCore, TimelineIsInLogOrderAndFiltersByTopicShipAndWindow) {
  const record::Voyage v = small_voyage();
  const std::vector<replay::Event> all = replay::timeline(v, {});
  ASSERT_EQ(all.size(), 15U);
  for (std::size_t i = 1; i < all.size(); ++i) {
    EXPECT_LE(all[i - 1].log_time_ns, all[i].log_time_ns);
  }
  // Same log time: topic order (PositionReport before ThrustCommand).
  EXPECT_EQ(all[0].topic, record::Topic::kPositionReport);
  EXPECT_EQ(all[1].topic, record::Topic::kThrustCommand);

  replay::Filter ship;
  ship.mmsi = {999'000'001};
  const std::vector<replay::Event> other = replay::timeline(v, ship);
  ASSERT_EQ(other.size(), 5U);
  for (const auto& e : other) {
    EXPECT_EQ(v.position_reports[e.index].sample.mmsi, 999'000'001U);
  }

  replay::Filter window;
  window.topics = {record::Topic::kThrustCommand};
  window.from_s = 1.0;
  window.to_s = 3.0;  // inclusive; the commands come 1 s, 2 s, 3 s after the first sample
  const std::vector<replay::Event> w = replay::timeline(v, window);
  ASSERT_EQ(w.size(), 3U);
  EXPECT_EQ(v.thrust_commands[w[0].index].sample.sequence_number, 1U);
  EXPECT_EQ(v.thrust_commands[w[2].index].sample.sequence_number, 3U);
}

TEST(ReplayCore, ShiftMovesEveryTimeButNoneAndTheSequenceNumbers) {
  const record::Voyage v = small_voyage();
  EXPECT_EQ(replay::sequence_span(v), 5U);
  ais::ThrustCommand c = command(2, kT0);
  c.own_state_time_ns = 0;  // none
  const ais::ThrustCommand s = replay::shifted(c, {1'000, 5});
  EXPECT_EQ(s.source_time_ns, kT0 + 1'000);
  EXPECT_EQ(s.leader_report_time_ns, c.leader_report_time_ns + 1'000);
  EXPECT_EQ(s.own_state_time_ns, 0);
  EXPECT_EQ(s.sequence_number, 7U);
  ais::OwnShipState own;
  own.position = report(kVessel, 4, kT0);
  const ais::OwnShipState o = replay::shifted(own, {-10, 1});
  EXPECT_EQ(o.position.source_time_ns, kT0 - 10);
  EXPECT_EQ(o.position.sequence_number, 5U);
}

}  // namespace
}  // namespace alongside
