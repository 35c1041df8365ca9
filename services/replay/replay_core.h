#pragma once
// The logic of alongside-replay apart from its DDS shell: which samples of a recorded voyage
// are republished, in which order, and with which times (issue 8, docs/recording.md).
// No DDS, no clock.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "common/ais/messages.h"
#include "common/record/topic_codec.h"
#include "common/record/voyage.h"

namespace alongside::replay {

/// What to replay. Empty lists: everything.
struct Filter {
  std::vector<record::Topic> topics;
  /// Samples whose ship is one of these: PositionReport / StaticVoyageData / OwnShipState by
  /// mmsi, ThrustCommand / StationSetpoint / CoordinationStatus by vessel_mmsi.
  std::vector<std::uint32_t> mmsi;
  /// Window in log time, s from the first sample of the log (before filtering).
  std::optional<double> from_s, to_s;
};

/// One sample to publish: voyage.<topic>[index], due at log_time_ns.
struct Event {
  std::int64_t log_time_ns = 0;
  record::Topic topic = record::Topic::kPositionReport;
  std::size_t index = 0;
};

/// The ship a sample is about (see Filter::mmsi).
std::uint32_t ship_of(const ais::PositionReport& s);
std::uint32_t ship_of(const ais::StaticVoyageData& s);
std::uint32_t ship_of(const ais::OwnShipState& s);
std::uint32_t ship_of(const ais::ThrustCommand& s);
std::uint32_t ship_of(const ais::StationSetpoint& s);
std::uint32_t ship_of(const ais::CoordinationStatus& s);

/// The samples `filter` keeps, ordered by log time; samples with equal log times keep the
/// order they have in the log within a topic, and topic order (enum Topic) across topics.
std::vector<Event> timeline(const record::Voyage& voyage, const Filter& filter);

/// The first log time of the voyage (any topic), if it has a sample.
std::optional<std::int64_t> first_log_time_ns(const record::Voyage& voyage);

/// How a replayed sample's times and sequence number change (--retime, --loop):
/// source_time_ns += shift_ns (and ThrustCommand's leader_report_time_ns / own_state_time_ns
/// when not 0, "none"), sequence_number += sequence_offset.
struct Shift {
  std::int64_t shift_ns = 0;
  std::uint64_t sequence_offset = 0;
};
ais::PositionReport shifted(ais::PositionReport s, const Shift& by);
ais::StaticVoyageData shifted(ais::StaticVoyageData s, const Shift& by);
ais::OwnShipState shifted(ais::OwnShipState s, const Shift& by);
ais::ThrustCommand shifted(ais::ThrustCommand s, const Shift& by);
ais::StationSetpoint shifted(ais::StationSetpoint s, const Shift& by);
ais::CoordinationStatus shifted(ais::CoordinationStatus s, const Shift& by);

/// The largest sequence_number in the voyage + 1 (the offset between two loops, so that a
/// looped replay never repeats a sequence number a receiver has seen).
std::uint64_t sequence_span(const record::Voyage& voyage);

}  // namespace alongside::replay
