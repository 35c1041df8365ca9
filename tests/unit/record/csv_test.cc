// record::write_csv (common/record/csv.h): one RFC 4180 CSV per Protobuf channel, by
// reflection: enum names, nested dotted columns, repeated joined with ';', quoting, and a note
// for a non-Protobuf channel.

#include "common/record/csv.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/record/foxglove.h"
#include "tests/unit/record/log_fixture.h"
#include "tests/unit/record/record_samples.h"

namespace alongside::record {
namespace {

using namespace alongside::record::test;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// CRLF-separated lines.
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t p; (p = text.find("\r\n", start)) != std::string::npos; start = p + 2) {
    out.push_back(text.substr(start, p - start));
  }
  EXPECT_EQ(start, text.size()) << "last line not CRLF-terminated";
  return out;
}

TEST(WriteCsv, ProtobufChannelsByReflection) {
  ScratchDir dir;
  const std::string log = dir.file("log.mcap");
  {
    mcap::Writer w(log, {});
    const auto ids = declare_topics(w);
    ais::StationSetpoint sp = sample_station_setpoint();
    w.write(ids.at(Topic::kStationSetpoint), 4, 100, 90,
            to_proto(dds::to_dds(sp)).SerializeAsString());
    ais::StaticVoyageData s = sample_static_voyage_data();  // name has a comma and quotes
    w.write(ids.at(Topic::kStaticVoyageData), 0, 101, 91,
            to_proto(dds::to_dds(s)).SerializeAsString());
    const std::uint16_t fix_schema = w.add_schema(
        "foxglove.LocationFix", "protobuf", descriptor_set(foxglove::LocationFix::descriptor()));
    const std::uint16_t fix = w.add_channel(fix_schema, "/leader/fix", "protobuf", {});
    foxglove::LocationFix f = *location_fix(63.5, 10.25, 2'500'000'001, "leader");
    f.add_position_covariance(1.5);
    f.add_position_covariance(-2.0);
    f.set_position_covariance_type(foxglove::LocationFix::DIAGONAL_KNOWN);
    w.write(fix, 9, 102, 92, f.SerializeAsString());
    foxglove::LocationFix no_time;  // absent nested message: empty cells
    no_time.set_frame_id("multi\nline");
    w.write(fix, 10, 103, 93, no_time.SerializeAsString());
    const std::uint16_t j = w.add_channel(0, "/json", "json", {});
    w.write(j, 0, 104, 94, "{\"a\":1}");
    w.close();
  }
  std::vector<std::string> notes;
  const std::string out = dir.file("csv");
  const std::vector<std::string> files = write_csv(log, out, &notes);
  // Six Alongside channels (declared, empty ones too) and the LocationFix one.
  ASSERT_EQ(files.size(), 7u);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("/json"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("not a protobuf channel"), std::string::npos) << notes[0];
  for (const auto& f : files) EXPECT_TRUE(std::filesystem::exists(f)) << f;

  // Enums by name; every column, in declaration order.
  const auto sp = lines_of(slurp(out + "/alongside_station_setpoint.csv"));
  ASSERT_EQ(sp.size(), 2u);
  EXPECT_EQ(sp[0],
            "log_time_ns,publish_time_ns,sequence,vessel_mmsi,leader_mmsi,sequence_number,"
            "source_time_ns,distance_m,bearing_rad,heading_offset_rad,scheme,feedback,action");
  EXPECT_EQ(sp[1],
            "100,90,4,257000002,257000001,2,1765000003000000000,55.5,1.5707963267948966,"
            "-0.10000000000000001,SCHEME_VIRTUAL_VEHICLE,FEEDBACK_OUTPUT,ACTION_BREAK_AWAY");

  // RFC 4180 quoting of a value with a comma and quotes.
  const auto sv = lines_of(slurp(out + "/alongside_static_voyage_data.csv"));
  ASSERT_EQ(sv.size(), 2u);
  EXPECT_NE(sv[1].find(",\"NORMAND, \"\"SUPPLY\"\"\","), std::string::npos) << sv[1];
  EXPECT_NE(sv[1].find(",AIS_CLASS_B,"), std::string::npos) << sv[1];

  // Nested messages dotted, repeated joined with ';', absent nested -> empty, newline quoted.
  const std::string fix_text = slurp(out + "/leader_fix.csv");
  EXPECT_EQ(fix_text,
            "log_time_ns,publish_time_ns,sequence,timestamp.seconds,timestamp.nanos,frame_id,"
            "latitude,longitude,altitude,position_covariance,position_covariance_type\r\n"
            "102,92,9,2,500000001,leader,63.5,10.25,0,1.5;-2,DIAGONAL_KNOWN\r\n"
            "103,93,10,,,\"multi\nline\",0,0,0,,UNKNOWN\r\n");

  // Empty channels still get their header.
  const auto pr = lines_of(slurp(out + "/alongside_position_report.csv"));
  ASSERT_EQ(pr.size(), 1u);
  EXPECT_EQ(pr[0].rfind("log_time_ns,publish_time_ns,sequence,mmsi,ais_class,", 0), 0u);
}

TEST(WriteCsv, RepeatedMessagesAsTextAndUnparsableRowsNoted) {
  ScratchDir dir;
  const std::string log = dir.file("scene.mcap");
  {
    mcap::Writer w(log, {});
    const std::uint16_t s = w.add_schema("foxglove.SceneUpdate", "protobuf",
                                         descriptor_set(foxglove::SceneUpdate::descriptor()));
    const std::uint16_t c = w.add_channel(s, "/scene", "protobuf", {});
    ScenePose p;
    p.mmsi = 42;
    p.heading_rad = 0.0;
    p.length_m = 10.0;
    p.beam_m = 4.0;
    w.write(c, 0, 1, 1, scene_update({p, p}).SerializeAsString());
    w.write(c, 1, 2, 2, std::string("\xff\xff", 2));
    // A second channel on the same topic gets its own file.
    const std::uint16_t c2 = w.add_channel(s, "/scene", "protobuf", {});
    w.write(c2, 0, 3, 3, foxglove::SceneUpdate().SerializeAsString());
    w.close();
  }
  std::vector<std::string> notes;
  const auto files = write_csv(log, dir.file("out"), &notes);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(std::filesystem::path(files[0]).filename(), "scene.csv");
  EXPECT_EQ(std::filesystem::path(files[1]).filename(), "scene_2.csv");
  const auto rows = lines_of(slurp(files[0]));
  ASSERT_EQ(rows.size(), 2u);  // the bad row skipped
  EXPECT_EQ(rows[0], "log_time_ns,publish_time_ns,sequence,deletions,entities");
  // Two entities joined with ';', each in text format (quoted: it holds quotes).
  EXPECT_NE(rows[1].find("id: \"\"ship/42\"\""), std::string::npos) << rows[1];
  EXPECT_NE(rows[1].find(";"), std::string::npos);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("channel 1 sequence 1: does not parse as foxglove.SceneUpdate"),
            std::string::npos)
      << notes[0];
  EXPECT_THROW(write_csv(dir.file("nope.mcap"), dir.file("out2")), std::runtime_error);
}

}  // namespace
}  // namespace alongside::record
