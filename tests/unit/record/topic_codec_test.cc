// common/record/topic_codec.h: the six topics, dds <-> proto round trips of every field,
// FileDescriptorSets that decode the bytes through a DynamicMessage, and unknown fields of a
// newer schema version.

#include "common/record/topic_codec.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <set>

#include "common/dds/adapter.h"
#include "foxglove/LocationFix.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "services/common/fleet.h"
#include "tests/unit/record/record_samples.h"

namespace alongside::record {
namespace {

namespace pb = google::protobuf;
using namespace alongside::record::test;

/// Every field of a proto3 message is present (non-default), i.e. the sample set it and
/// to_proto copied it.
void expect_every_field_set(const pb::Message& m) {
  const pb::Descriptor* d = m.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    EXPECT_TRUE(m.GetReflection()->HasField(m, d->field(i)))
        << d->full_name() << "." << d->field(i)->name() << " is default after to_proto";
  }
}

/// dds -> proto -> dds, directly and through the serialized bytes.
template <typename Dds>
void expect_round_trip(const Dds& in) {
  const auto proto = to_proto(in);
  expect_every_field_set(proto);
  EXPECT_TRUE(from_proto(proto) == in) << proto.DebugString();
  decltype(to_proto(in)) parsed;
  ASSERT_TRUE(parsed.ParseFromString(proto.SerializeAsString()));
  EXPECT_TRUE(from_proto(parsed) == in) << parsed.DebugString();
  EXPECT_TRUE(skipped_fields(parsed).empty());
}

TEST(TopicCodec, TopicsTableMatchesFleetTopicsAndProtoNames) {
  ASSERT_EQ(topics().size(), 6u);
  const std::vector<std::pair<const char*, const pb::Descriptor*>> want = {
      {service::topics::kPositionReport, v1::PositionReport::descriptor()},
      {service::topics::kStaticVoyageData, v1::StaticVoyageData::descriptor()},
      {service::topics::kOwnShipState, v1::OwnShipState::descriptor()},
      {service::topics::kThrustCommand, v1::ThrustCommand::descriptor()},
      {service::topics::kStationSetpoint, v1::StationSetpoint::descriptor()},
      {service::topics::kCoordinationStatus, v1::CoordinationStatus::descriptor()},
  };
  for (std::size_t i = 0; i < want.size(); ++i) {
    const TopicInfo& t = topics()[i];
    EXPECT_EQ(static_cast<std::size_t>(t.topic), i);
    EXPECT_EQ(t.dds_topic, want[i].first);
    EXPECT_EQ(t.proto_name, want[i].second->full_name());
    EXPECT_EQ(descriptor(t.topic), want[i].second);
    EXPECT_EQ(topic_by_dds_name(t.dds_topic), t.topic);
    EXPECT_EQ(topic_by_proto_name(t.proto_name), t.topic);
  }
  EXPECT_FALSE(topic_by_dds_name("alongside/nope"));
  EXPECT_FALSE(topic_by_proto_name("alongside.v1.Nope"));
  EXPECT_FALSE(topic_by_proto_name("PositionReport"));
}

TEST(TopicCodec, EveryFieldOfEveryTypeRoundTrips) {
  expect_round_trip(dds::to_dds(sample_position_report()));
  expect_round_trip(dds::to_dds(sample_static_voyage_data()));
  expect_round_trip(dds::to_dds(sample_own_ship_state()));
  expect_round_trip(dds::to_dds(sample_thrust_command()));
  expect_round_trip(dds::to_dds(sample_station_setpoint()));
  expect_round_trip(dds::to_dds(sample_coordination_status()));
}

TEST(TopicCodec, SentinelsAndExtremesKept) {
  ais::PositionReport na;  // every AIS field n/a
  na.mmsi = 257'000'009;
  const dds::PositionReport d = dds::to_dds(na);
  const v1::PositionReport p = to_proto(d);
  EXPECT_EQ(p.latitude_deg(), 91.0);
  EXPECT_EQ(p.longitude_deg(), 181.0);
  EXPECT_EQ(p.true_heading_deg(), 511.0);
  EXPECT_EQ(p.cog_deg(), 360.0);
  EXPECT_EQ(p.sog_kn(), 102.3);
  EXPECT_EQ(p.rate_of_turn_deg_per_min(), -731.386);
  EXPECT_EQ(p.utc_second(), 60u);
  EXPECT_EQ(p.navigation_status(), 15u);
  EXPECT_TRUE(from_proto(p) == d);

  ais::ThrustCommand t = sample_thrust_command();
  t.sequence_number = UINT64_MAX;
  t.source_time_ns = INT64_MIN;
  t.valid_for_ns = INT64_MAX;
  t.force_x_n = -0.0;
  t.force_y_n = 1e-300;
  t.moment_z_nm = 5e-324;  // denormal min
  const dds::ThrustCommand dt = dds::to_dds(t);
  EXPECT_TRUE(from_proto(to_proto(dt)) == dt);
  EXPECT_TRUE(std::signbit(from_proto(to_proto(dt)).force_x_n()));
}

TEST(TopicCodec, OutOfRangeEnumsSurviveBothWays) {
  dds::CoordinationStatus c = dds::to_dds(sample_coordination_status());
  c.mode(static_cast<dds::CoordinationMode>(77u));
  c.scheme(static_cast<dds::Scheme>(0xFFFFFFFFu));
  const v1::CoordinationStatus p = to_proto(c);
  EXPECT_EQ(static_cast<int>(p.mode()), 77);
  v1::CoordinationStatus parsed;
  ASSERT_TRUE(parsed.ParseFromString(p.SerializeAsString()));
  const dds::CoordinationStatus back = from_proto(parsed);
  EXPECT_EQ(static_cast<std::uint32_t>(back.mode()), 77u);
  EXPECT_EQ(static_cast<std::uint32_t>(back.scheme()), 0xFFFFFFFFu);
  EXPECT_TRUE(back == c);
}

TEST(TopicCodec, OversizedSmallIntegersSaturateInsteadOfWrapping) {
  v1::StaticVoyageData p = to_proto(dds::to_dds(sample_static_voyage_data()));
  p.set_ship_type(256);    // octet: would wrap to 0 (n/a) -- must stay invalid
  p.set_to_bow_m(70'000);  // unsigned short
  p.set_eta_hour(1'000'000);
  const dds::StaticVoyageData d = from_proto(p);
  EXPECT_EQ(d.ship_type(), 255);
  EXPECT_EQ(d.to_bow_m(), 65535);
  EXPECT_EQ(d.eta_hour(), 255);
  v1::PositionReport r = to_proto(dds::to_dds(sample_position_report()));
  r.set_utc_second(300);
  EXPECT_EQ(from_proto(r).utc_second(), 255);
}

TEST(TopicCodec, DescriptorSetBuildsInOrderAndDecodesTheBytes) {
  const std::vector<std::string> bytes = {
      to_proto(dds::to_dds(sample_position_report())).SerializeAsString(),
      to_proto(dds::to_dds(sample_static_voyage_data())).SerializeAsString(),
      to_proto(dds::to_dds(sample_own_ship_state())).SerializeAsString(),
      to_proto(dds::to_dds(sample_thrust_command())).SerializeAsString(),
      to_proto(dds::to_dds(sample_station_setpoint())).SerializeAsString(),
      to_proto(dds::to_dds(sample_coordination_status())).SerializeAsString(),
  };
  for (const TopicInfo& t : topics()) {
    pb::FileDescriptorSet set;
    ASSERT_TRUE(set.ParseFromString(descriptor_set(t.topic)));
    ASSERT_EQ(set.file_size(), 1);  // alongside.proto imports nothing
    EXPECT_EQ(set.file(0).name(), "idl/alongside.proto");
    EXPECT_EQ(set.file(0).package(), "alongside.v1");
    pb::DescriptorPool pool;  // no fallback database: dependencies must come first
    for (const pb::FileDescriptorProto& f : set.file()) ASSERT_NE(pool.BuildFile(f), nullptr);
    const pb::Descriptor* d = pool.FindMessageTypeByName(std::string(t.proto_name));
    ASSERT_NE(d, nullptr) << t.proto_name;
    EXPECT_NE(d, descriptor(t.topic));  // a pool of its own, not the generated descriptor
    pb::DynamicMessageFactory factory(&pool);
    std::unique_ptr<pb::Message> dyn(factory.GetPrototype(d)->New());
    const std::string& b = bytes[static_cast<std::size_t>(t.topic)];
    ASSERT_TRUE(dyn->ParseFromString(b));
    // Same field names, numbers and values: the text forms agree field for field.
    std::unique_ptr<pb::Message> gen(
        pb::MessageFactory::generated_factory()->GetPrototype(descriptor(t.topic))->New());
    ASSERT_TRUE(gen->ParseFromString(b));
    EXPECT_EQ(dyn->DebugString(), gen->DebugString());
    EXPECT_EQ(dyn->GetDescriptor()->field_count(), gen->GetDescriptor()->field_count());
    EXPECT_EQ(dyn->SerializeAsString(), b);
  }
  // A value checked by name through reflection, with full precision.
  pb::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(descriptor_set(Topic::kPositionReport)));
  pb::DescriptorPool pool;
  ASSERT_NE(pool.BuildFile(set.file(0)), nullptr);
  const pb::Descriptor* d = pool.FindMessageTypeByName("alongside.v1.PositionReport");
  pb::DynamicMessageFactory factory(&pool);
  std::unique_ptr<pb::Message> dyn(factory.GetPrototype(d)->New());
  ASSERT_TRUE(dyn->ParseFromString(bytes[0]));
  EXPECT_EQ(dyn->GetReflection()->GetDouble(*dyn, d->FindFieldByName("latitude_deg")),
            sample_position_report().latitude_deg);
  EXPECT_EQ(dyn->GetReflection()->GetEnumValue(*dyn, d->FindFieldByName("ais_class")), 1);
}

TEST(TopicCodec, FoxgloveDescriptorSetsCarryTheirImportsDependenciesFirst) {
  for (const pb::Descriptor* top :
       {foxglove::SceneUpdate::descriptor(), foxglove::LocationFix::descriptor()}) {
    pb::FileDescriptorSet set;
    ASSERT_TRUE(set.ParseFromString(descriptor_set(top)));
    pb::DescriptorPool pool;
    std::set<std::string> names;
    for (const pb::FileDescriptorProto& f : set.file()) {
      ASSERT_NE(pool.BuildFile(f), nullptr) << f.name();
      EXPECT_TRUE(names.insert(f.name()).second) << "twice: " << f.name();
    }
    EXPECT_EQ(set.file(set.file_size() - 1).name(), top->file()->name());
    EXPECT_TRUE(names.count("google/protobuf/timestamp.proto"));
    ASSERT_NE(pool.FindMessageTypeByName(top->full_name()), nullptr);
  }
  pb::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(descriptor_set(foxglove::SceneUpdate::descriptor())));
  std::set<std::string> names;
  for (const auto& f : set.file()) names.insert(f.name());
  for (const char* n :
       {"foxglove/SceneUpdate.proto", "foxglove/SceneEntity.proto", "foxglove/CubePrimitive.proto",
        "foxglove/ArrowPrimitive.proto", "foxglove/TextPrimitive.proto", "foxglove/Pose.proto",
        "foxglove/Vector3.proto", "foxglove/Quaternion.proto", "foxglove/Color.proto",
        "google/protobuf/duration.proto"}) {
    EXPECT_TRUE(names.count(n)) << n;
  }
  EXPECT_THROW(descriptor_set(static_cast<const pb::Descriptor*>(nullptr)), std::invalid_argument);
}

/// A "v2" alongside.proto: CoordinationStatus with a field 63 (uint64) and a new message
/// field 64, built from the real v1 file so every other field is the same.
struct V2Schema {
  pb::DescriptorPool pool;
  pb::DynamicMessageFactory factory{&pool};
  const pb::Descriptor* status = nullptr;

  V2Schema() {
    pb::FileDescriptorSet set;
    set.ParseFromString(descriptor_set(Topic::kCoordinationStatus));
    pb::FileDescriptorProto file = set.file(0);
    for (pb::DescriptorProto& m : *file.mutable_message_type()) {
      if (m.name() != "CoordinationStatus") continue;
      pb::FieldDescriptorProto* f = m.add_field();
      f->set_name("thruster_temperature_count");
      f->set_number(63);
      f->set_type(pb::FieldDescriptorProto::TYPE_UINT64);
      f->set_label(pb::FieldDescriptorProto::LABEL_OPTIONAL);
      pb::FieldDescriptorProto* g = m.add_field();
      g->set_name("extra_text");
      g->set_number(64);
      g->set_type(pb::FieldDescriptorProto::TYPE_STRING);
      g->set_label(pb::FieldDescriptorProto::LABEL_OPTIONAL);
    }
    pool.BuildFile(file);
    status = pool.FindMessageTypeByName("alongside.v1.CoordinationStatus");
  }

  /// A v2 CoordinationStatus: the v1 sample plus field 63 (and 64 when text is non-empty).
  std::string bytes(std::uint64_t field63, const std::string& text = "") {
    std::unique_ptr<pb::Message> m(factory.GetPrototype(status)->New());
    m->ParseFromString(to_proto(dds::to_dds(sample_coordination_status())).SerializeAsString());
    m->GetReflection()->SetUInt64(m.get(), status->FindFieldByNumber(63), field63);
    if (!text.empty()) {
      m->GetReflection()->SetString(m.get(), status->FindFieldByNumber(64), text);
    }
    return m->SerializeAsString();
  }
};

TEST(TopicCodec, SkippedFieldsFindsTheFieldsOfANewerVersion) {
  V2Schema v2;
  ASSERT_NE(v2.status, nullptr);
  v1::CoordinationStatus old;
  ASSERT_TRUE(old.ParseFromString(v2.bytes(1234, "hello")));
  // The v1 reader keeps every field it knows ...
  EXPECT_TRUE(from_proto(old) == dds::to_dds(sample_coordination_status()));
  // ... and names the ones it does not.
  EXPECT_EQ(skipped_fields(old),
            (std::vector<std::string>{"alongside.v1.CoordinationStatus field 63 (varint)",
                                      "alongside.v1.CoordinationStatus field 64 "
                                      "(length-delimited)"}));
  const std::vector<SkippedField> list = skipped_field_list(old);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].number, 63);
  // A v1 message has none.
  v1::CoordinationStatus plain;
  ASSERT_TRUE(plain.ParseFromString(
      to_proto(dds::to_dds(sample_coordination_status())).SerializeAsString()));
  EXPECT_TRUE(skipped_fields(plain).empty());
}

TEST(TopicCodec, SkippedFieldsLooksIntoNestedMessages) {
  // A SceneUpdate whose entity carries an unknown fixed32 field 99.
  foxglove::SceneUpdate u;
  u.add_entities()->set_id("ship/1");
  std::string entity = u.entities(0).SerializeAsString();
  entity += static_cast<char>(((99 << 3 | 5) & 0x7F) | 0x80);  // tag 99, wire type 5 (fixed32)
  entity += static_cast<char>((99 << 3 | 5) >> 7);
  entity += std::string("\x01\x02\x03\x04", 4);
  std::string update;
  update += static_cast<char>(2 << 3 | 2);  // field 2 (entities), length-delimited
  update += static_cast<char>(entity.size());
  update += entity;
  foxglove::SceneUpdate parsed;
  ASSERT_TRUE(parsed.ParseFromString(update));
  ASSERT_EQ(parsed.entities_size(), 1);
  EXPECT_EQ(parsed.entities(0).id(), "ship/1");
  EXPECT_EQ(skipped_fields(parsed),
            (std::vector<std::string>{"foxglove.SceneEntity field 99 (fixed32)"}));
}

}  // namespace
}  // namespace alongside::record
