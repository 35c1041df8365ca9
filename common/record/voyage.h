#pragma once
// A recorded voyage as typed samples (issue 8): what alongside-report and
// alongside-follower --rerun read from an MCAP log written by alongside-record.
// record::read_voyage (voyage.cc) fills it from the log's Protobuf channels through the codecs
// of common/record/topic_codec.h; the analysis code sees plain alongside::ais structs only.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/ais/messages.h"

namespace alongside::record {

/// One sample as the recorder received it.
template <typename T>
struct Stamped {
  /// When the recorder received it: ns since the Unix epoch on the recorder's clock (the
  /// fleet's scaled clock when it runs in a fleet; MCAP Message.log_time).
  std::int64_t log_time_ns = 0;
  /// The sample's own source_time_ns (MCAP Message.publish_time).
  std::int64_t publish_time_ns = 0;
  T sample;
};

/// Every Alongside topic of a log, each vector in log order (log_time_ns, then file order).
struct Voyage {
  std::vector<Stamped<ais::PositionReport>> position_reports;
  std::vector<Stamped<ais::StaticVoyageData>> static_voyage_data;
  std::vector<Stamped<ais::OwnShipState>> own_ship_states;
  std::vector<Stamped<ais::ThrustCommand>> thrust_commands;
  std::vector<Stamped<ais::StationSetpoint>> station_setpoints;
  std::vector<Stamped<ais::CoordinationStatus>> coordination_statuses;
  /// The recorder's "alongside.fleet" metadata: epoch_unix_ns, time_scale, origin_lat_deg,
  /// origin_lon_deg, domain, recorder, command_line (strings, as written).
  std::map<std::string, std::string> fleet;
  /// What the reader could not use, one line each, naming file, offset and reason: a torn
  /// tail, a chunk with a bad CRC, a channel of an unknown schema, fields of a newer schema
  /// version it skipped.
  std::vector<std::string> notes;
};

/// The MCAP files of a log, in order: `path` itself when it is a file; every "*.mcap" in it
/// (sorted by name) when it is a directory; else the rotated set "<path>_000.mcap",
/// "<path>_001.mcap", ... (a trailing ".mcap" on path is dropped first), as far as it is
/// contiguous. Throws std::runtime_error naming path when none is found.
std::vector<std::string> log_files(const std::string& path);

/// Reads a log written by alongside-record (one MCAP file or a rotated set, see log_files())
/// into typed samples (common/record/voyage.cc):
/// - every channel whose schema is an Alongside topic (alongside.v1.*, schema and message
///   encoding "protobuf", common/record/topic_codec.h) is parsed and converted proto -> dds ->
///   ais (record::from_proto, dds::to_plain); each vector sorted by log time (stable);
/// - `fleet` from the metadata record "alongside.fleet";
/// - `notes`: the MCAP reader's problems (torn tail, bad chunk CRC ...), channels that are not
///   Alongside topics ("channel 7 topic /x schema foo.Bar: not an Alongside topic, skipped";
///   not for the recorder's own Foxglove views, foxglove.* on /alongside/...),
///   samples that do not parse (named by offset and channel; skipped), and unknown fields
///   of a newer schema version, aggregated per topic ("CoordinationStatus: newer schema
///   version 2 (reader 1): field 63 skipped in 1200 samples").
/// Throws std::runtime_error (mcap::FormatError) naming the file when no file of the log can
/// be opened as MCAP; a refused file within a rotated set is a note.
Voyage read_voyage(const std::string& path);

}  // namespace alongside::record
