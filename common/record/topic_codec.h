#pragma once
// The Protobuf side of the recorder (issue 8): the six Alongside topics, their schema
// (idl/alongside.proto, package alongside.v1) and lossless conversions between the DDS wire
// types (idl/alongside.idl, namespace alongside::dds) and the Protobuf messages (namespace
// alongside::v1) that alongside-record writes to MCAP and record::read_voyage reads back.
//
// - to_proto / from_proto copy every field, same names, same units, sentinels kept:
//   from_proto(to_proto(x)) == x for every x. Enums are copied by number (proto3 enums are
//   open), so an out-of-range value stays out of range, as in common/dds/adapter.h. The
//   other way, octet / unsigned short fields (uint32 in Protobuf) above 255 / 65535 saturate
//   to 255 / 65535 (still invalid for alongside::ais::validate()), and strings longer than
//   the IDL bound are truncated by Fast DDS's fixed_string, as dds::to_dds does.
// - descriptor_set(): the schema as MCAP wants it for schema encoding "protobuf"
//   (https://mcap.dev/spec/registry#protobuf): a serialized google.protobuf.FileDescriptorSet
//   holding the message's file and every file it imports, dependencies first.
// - skipped_fields(): the fields a parse kept as unknown fields, i.e. fields of a newer schema
//   version this reader (kSchemaVersion) does not know.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "idl/alongside.h"
#include "idl/alongside.pb.h"

namespace google::protobuf {
class Descriptor;
class Message;
}  // namespace google::protobuf

namespace alongside::record {

/// Version of idl/alongside.proto. Bump it when a field is added (fields are only ever added);
/// alongside-record writes it to each channel's metadata as "schema_version".
inline constexpr int kSchemaVersion = 1;
/// The MCAP channel metadata key that carries kSchemaVersion.
inline constexpr std::string_view kSchemaVersionKey = "schema_version";

/// The six Alongside topics, one per IDL struct.
enum class Topic {
  kPositionReport,
  kStaticVoyageData,
  kOwnShipState,
  kThrustCommand,
  kStationSetpoint,
  kCoordinationStatus
};

struct TopicInfo {
  Topic topic;
  /// The DDS topic name, service::topics::k* (services/common/fleet.h), e.g.
  /// "alongside/position_report"; also the MCAP channel topic.
  std::string_view dds_topic;
  /// The full Protobuf message name, e.g. "alongside.v1.PositionReport"; the MCAP schema name.
  std::string_view proto_name;
};

/// All six topics, in the order of enum Topic.
const std::vector<TopicInfo>& topics();
const TopicInfo& topic_info(Topic t);
std::optional<Topic> topic_by_dds_name(std::string_view dds_topic);
std::optional<Topic> topic_by_proto_name(std::string_view proto_name);
/// The DDS topic without "alongside/" ("position_report", ...): the names of the recorder's and
/// the replay's --topics option and of the recorder's record_<short name>_reader profiles.
std::string_view short_name(const TopicInfo& t);
std::optional<Topic> topic_by_short_name(std::string_view name);
/// The generated message's descriptor of a topic (alongside.v1.*).
const google::protobuf::Descriptor* descriptor(Topic t);

/// Serialized google.protobuf.FileDescriptorSet of the file that defines `d` and every file it
/// imports (transitively), dependencies first, each once. Throws std::invalid_argument on null.
std::string descriptor_set(const google::protobuf::Descriptor* d);
std::string descriptor_set(Topic t);

// ---- dds <-> proto, every field, both ways lossless --------------------------------------
v1::PositionReport to_proto(const dds::PositionReport& msg);
dds::PositionReport from_proto(const v1::PositionReport& msg);

v1::StaticVoyageData to_proto(const dds::StaticVoyageData& msg);
dds::StaticVoyageData from_proto(const v1::StaticVoyageData& msg);

v1::OwnShipState to_proto(const dds::OwnShipState& msg);
dds::OwnShipState from_proto(const v1::OwnShipState& msg);

v1::ThrustCommand to_proto(const dds::ThrustCommand& msg);
dds::ThrustCommand from_proto(const v1::ThrustCommand& msg);

v1::StationSetpoint to_proto(const dds::StationSetpoint& msg);
dds::StationSetpoint from_proto(const v1::StationSetpoint& msg);

v1::CoordinationStatus to_proto(const dds::CoordinationStatus& msg);
dds::CoordinationStatus from_proto(const v1::CoordinationStatus& msg);

/// The unknown fields of `m` and of every message nested in it (a newer schema version's
/// additions), one line each: "alongside.v1.CoordinationStatus field 63 (varint)"; nested
/// ones name the nested message's type. Wire types: varint, fixed64, length-delimited,
/// group, fixed32. Empty when the parse knew every field.
std::vector<std::string> skipped_fields(const google::protobuf::Message& m);

/// The unknown field numbers of `m` (top level and nested), for aggregation in notes.
struct SkippedField {
  std::string message;  ///< full name of the message type that held it
  int number = 0;
  std::string wire_type;  ///< "varint", "fixed64", "length-delimited", "group", "fixed32"
};
std::vector<SkippedField> skipped_field_list(const google::protobuf::Message& m);

}  // namespace alongside::record
