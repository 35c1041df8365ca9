// record::read_voyage (common/record/voyage.h) on logs written with alongside::mcap's Writer:
// every topic back as plain structs in log order, the fleet metadata, and notes for what it
// could not use (unknown channels, unparsable samples, newer schema fields, a torn tail).

#include "common/record/voyage.h"

#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/unit/record/log_fixture.h"
#include "tests/unit/record/record_samples.h"

namespace alongside::record {
namespace {

namespace pb = google::protobuf;
using namespace alongside::record::test;

template <typename Plain>
std::string bytes_of(const Plain& p) {
  return to_proto(dds::to_dds(p)).SerializeAsString();
}

bool any_note_has(const Voyage& v, const std::string& needle) {
  for (const std::string& n : v.notes) {
    if (n.find(needle) != std::string::npos) return true;
  }
  return false;
}

std::string all_notes(const Voyage& v) {
  std::string s;
  for (const auto& n : v.notes) s += n + "\n";
  return s;
}

TEST(ReadVoyage, EveryTopicBackInLogOrderWithFleetMetadata) {
  ScratchDir dir;
  const std::string path = dir.file("voyage.mcap");
  {
    mcap::WriterOptions o;
    o.chunk_bytes = 512;  // several chunks
    mcap::Writer w(path, o);
    w.add_metadata("alongside.fleet", {{"origin_lat_deg", "63.45"}, {"time_scale", "10"}});
    const auto ids = declare_topics(w);
    // Position reports written out of log order: 3, 1, 2 (log times), stable for equal times.
    std::uint32_t seq = 0;
    for (const std::uint64_t t : {3'000u, 1'000u, 2'000u, 2'000u}) {
      ais::PositionReport p = sample_position_report(seq);
      w.write(ids.at(Topic::kPositionReport), seq++, t,
              static_cast<std::uint64_t>(p.source_time_ns), bytes_of(p));
    }
    w.write(ids.at(Topic::kStaticVoyageData), 0, 1'500, 1'400,
            bytes_of(sample_static_voyage_data()));
    w.write(ids.at(Topic::kOwnShipState), 0, 1'600, 1'550, bytes_of(sample_own_ship_state()));
    w.write(ids.at(Topic::kThrustCommand), 0, 1'700, 1'650, bytes_of(sample_thrust_command()));
    w.write(ids.at(Topic::kStationSetpoint), 0, 1'800, 1'750, bytes_of(sample_station_setpoint()));
    for (std::uint32_t i = 0; i < 50; ++i) {
      w.write(ids.at(Topic::kCoordinationStatus), i, 2'000 + i, 1'990 + i,
              bytes_of(sample_coordination_status(i)));
    }
    w.close();
  }
  const Voyage v = read_voyage(path);
  EXPECT_TRUE(v.notes.empty()) << all_notes(v);
  ASSERT_EQ(v.position_reports.size(), 4u);
  EXPECT_EQ(v.position_reports[0].log_time_ns, 1'000);
  EXPECT_EQ(v.position_reports[0].sample, sample_position_report(1));
  EXPECT_EQ(v.position_reports[1].sample.sequence_number, 2u);  // stable: file order kept
  EXPECT_EQ(v.position_reports[2].sample.sequence_number, 3u);
  EXPECT_EQ(v.position_reports[3].log_time_ns, 3'000);
  EXPECT_EQ(v.position_reports[3].sample, sample_position_report(0));
  EXPECT_EQ(v.position_reports[3].publish_time_ns, sample_position_report(0).source_time_ns);
  ASSERT_EQ(v.static_voyage_data.size(), 1u);
  EXPECT_EQ(v.static_voyage_data[0].sample, sample_static_voyage_data());
  EXPECT_EQ(v.static_voyage_data[0].publish_time_ns, 1'400);
  ASSERT_EQ(v.own_ship_states.size(), 1u);
  EXPECT_EQ(v.own_ship_states[0].sample, sample_own_ship_state());
  ASSERT_EQ(v.thrust_commands.size(), 1u);
  EXPECT_EQ(v.thrust_commands[0].sample, sample_thrust_command());
  ASSERT_EQ(v.station_setpoints.size(), 1u);
  EXPECT_EQ(v.station_setpoints[0].sample, sample_station_setpoint());
  ASSERT_EQ(v.coordination_statuses.size(), 50u);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(v.coordination_statuses[i].sample, sample_coordination_status(i));
  }
  EXPECT_EQ(v.fleet.at("origin_lat_deg"), "63.45");
  EXPECT_EQ(v.fleet.at("time_scale"), "10");
}

TEST(ReadVoyage, NotesForUnknownChannelsBadSamplesAndNewerSchemas) {
  ScratchDir dir;
  const std::string path = dir.file("notes.mcap");
  // A v2 CoordinationStatus schema with field 63.
  pb::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(descriptor_set(Topic::kCoordinationStatus)));
  pb::FileDescriptorProto file = set.file(0);
  for (pb::DescriptorProto& m : *file.mutable_message_type()) {
    if (m.name() != "CoordinationStatus") continue;
    pb::FieldDescriptorProto* f = m.add_field();
    f->set_name("new_counter");
    f->set_number(63);
    f->set_type(pb::FieldDescriptorProto::TYPE_UINT64);
    f->set_label(pb::FieldDescriptorProto::LABEL_OPTIONAL);
  }
  pb::DescriptorPool pool;
  ASSERT_NE(pool.BuildFile(file), nullptr);
  const pb::Descriptor* v2 = pool.FindMessageTypeByName("alongside.v1.CoordinationStatus");
  pb::DynamicMessageFactory factory(&pool);
  pb::FileDescriptorSet v2set;
  *v2set.add_file() = file;
  {
    mcap::Writer w(path, {});
    const std::uint16_t s =
        w.add_schema("alongside.v1.CoordinationStatus", "protobuf", v2set.SerializeAsString());
    const std::uint16_t status =
        w.add_channel(s, "alongside/coordination_status", "protobuf", {{"schema_version", "2"}});
    const std::uint16_t pr_schema = w.add_schema("alongside.v1.PositionReport", "protobuf",
                                                 descriptor_set(Topic::kPositionReport));
    const std::uint16_t pr = w.add_channel(pr_schema, "alongside/position_report", "protobuf", {});
    const std::uint16_t foreign = w.add_schema("foo.Bar", "protobuf", "");
    const std::uint16_t x = w.add_channel(foreign, "/x", "protobuf", {});
    const std::uint16_t json = w.add_schema("alongside.v1.ThrustCommand", "jsonschema", "{}");
    const std::uint16_t j = w.add_channel(json, "/json_thrust", "json", {});
    for (std::uint32_t i = 0; i < 12; ++i) {
      std::unique_ptr<pb::Message> m(factory.GetPrototype(v2)->New());
      ASSERT_TRUE(m->ParseFromString(bytes_of(sample_coordination_status(i))));
      m->GetReflection()->SetUInt64(m.get(), v2->FindFieldByNumber(63), 1000 + i);
      w.write(status, i, 10 + i, 10 + i, m->SerializeAsString());
    }
    w.write(pr, 0, 5, 5, bytes_of(sample_position_report(0)));
    w.write(pr, 1, 6, 6, std::string("\xff\xff\xff", 3));  // not a PositionReport
    w.write(pr, 2, 7, 7, std::string("\x0a\x10", 2));      // truncated length-delimited
    w.write(pr, 3, 8, 8, bytes_of(sample_position_report(3)));
    w.write(x, 0, 9, 9, "whatever");
    w.write(j, 0, 9, 9, "{}");
    w.close();
  }
  const Voyage v = read_voyage(path);
  ASSERT_EQ(v.coordination_statuses.size(), 12u);
  EXPECT_EQ(v.coordination_statuses[11].sample, sample_coordination_status(11));
  ASSERT_EQ(v.position_reports.size(), 2u);
  EXPECT_EQ(v.position_reports[1].sample, sample_position_report(3));
  EXPECT_TRUE(any_note_has(v,
                           "CoordinationStatus: newer schema version 2 (reader 1): field 63 "
                           "(varint) skipped in 12 samples"))
      << all_notes(v);
  EXPECT_TRUE(any_note_has(v,
                           "channel 3 topic /x schema foo.Bar: not an Alongside topic, "
                           "skipped"))
      << all_notes(v);
  EXPECT_TRUE(any_note_has(v, "/json_thrust")) << all_notes(v);
  EXPECT_TRUE(any_note_has(v, "channel 2 (alongside/position_report) sequence 1")) << all_notes(v);
  EXPECT_TRUE(any_note_has(v, "sample skipped (and 1 more on this channel)")) << all_notes(v);
  EXPECT_TRUE(any_note_has(v, path)) << all_notes(v);
}

TEST(ReadVoyage, RotatedSetReadInOrderAsOneVoyage) {
  ScratchDir dir;
  const std::string stem = dir.file("run");
  std::size_t files = 0;
  {
    mcap::WriterOptions o;
    o.chunk_bytes = 256;
    mcap::RotatingWriter w(stem, o, 2'000, 0);
    w.add_metadata("alongside.fleet", {{"domain", "7"}});
    const auto ids = declare_topics(w);
    for (std::uint32_t i = 0; i < 200; ++i) {
      w.write(ids.at(Topic::kThrustCommand), i, 1'000 + i, 1'000 + i,
              bytes_of(sample_thrust_command(i)));
    }
    w.close();
    files = w.files().size();
  }
  ASSERT_GE(files, 3u);
  for (const std::string& p : {stem, stem + ".mcap", dir.path().string()}) {
    const Voyage v = read_voyage(p);
    EXPECT_TRUE(v.notes.empty()) << p << "\n" << all_notes(v);
    ASSERT_EQ(v.thrust_commands.size(), 200u) << p;
    for (std::size_t i = 0; i < 200; ++i) {
      EXPECT_EQ(v.thrust_commands[i].sample, sample_thrust_command(i));
    }
    EXPECT_EQ(v.fleet.at("domain"), "7");
  }
  EXPECT_EQ(log_files(stem).size(), files);
}

TEST(ReadVoyage, TornTailKeepsCompleteChunksAndSaysWhere) {
  ScratchDir dir;
  const std::string path = dir.file("torn.mcap");
  {
    mcap::WriterOptions o;
    o.compression = mcap::Compression::kNone;
    mcap::Writer w(path, o);
    const auto ids = declare_topics(w);
    for (std::uint32_t i = 0; i < 10; ++i) {
      w.write(ids.at(Topic::kStationSetpoint), i, i, i, bytes_of(sample_station_setpoint()));
      w.flush();  // one chunk per message
    }
    w.close();
  }
  const auto size = std::filesystem::file_size(path);
  const Voyage whole = read_voyage(path);
  ASSERT_EQ(whole.station_setpoints.size(), 10u);
  // Cut into the middle of the file: some chunks survive, a torn tail is noted.
  std::filesystem::resize_file(path, size / 2);
  const Voyage torn = read_voyage(path);
  EXPECT_GT(torn.station_setpoints.size(), 0u);
  EXPECT_LT(torn.station_setpoints.size(), 10u);
  EXPECT_FALSE(torn.notes.empty());
  EXPECT_TRUE(any_note_has(torn, path)) << all_notes(torn);
  EXPECT_TRUE(any_note_has(torn, "offset")) << all_notes(torn);
}

TEST(ReadVoyage, RefusesWhatIsNotALog) {
  ScratchDir dir;
  EXPECT_THROW(
      {
        try {
          read_voyage(dir.file("missing.mcap"));
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  const std::string text = dir.file("text.mcap");
  std::ofstream(text) << "hello, not mcap\n";
  EXPECT_THROW(
      {
        try {
          read_voyage(text);
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("text.mcap"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  const std::string empty_dir = dir.file("empty");
  std::filesystem::create_directories(empty_dir);
  EXPECT_THROW(read_voyage(empty_dir), std::runtime_error);
}

}  // namespace
}  // namespace alongside::record
