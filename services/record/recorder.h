#pragma once
// The logic of alongside-record apart from its DDS shell (style.md "Math apart from
// middleware"): what goes into the MCAP log for each sample the DDS readers hand over, and the
// Foxglove channels derived from them. No DDS entities, no logging, no clock.
//
// Log layout (docs/recording.md):
//   one channel per Alongside topic, named as the DDS topic ("alongside/position_report", ...),
//     message encoding "protobuf", schema = the topic's alongside.v1 message as a serialized
//     FileDescriptorSet (record::descriptor_set), channel metadata schema_version, dds_topic;
//     each MCAP Message: log_time = when the recorder received it (the fleet's clock, Unix
//     ns), publish_time = the sample's source_time_ns, sequence = per-channel count from 0;
//   "/alongside/location/<mmsi>": foxglove.LocationFix per ship (from PositionReport and
//     OwnShipState), for Foxglove's Map panel;
//   "/alongside/scene": foxglove.SceneUpdate every scene_period_s of log time, every ship heard
//     in the last kSceneKeepS as a hull, heading arrow and label in frame "fleet_enu"
//     (record::scene_update), for the 3D panel's plan view;
//   metadata record "alongside.fleet": epoch_unix_ns, time_scale, origin_lat_deg,
//     origin_lon_deg, domain, recorder, command_line, schema_version.
//
// Threads: on_sample() runs on the DDS listener threads (it serializes there, then queues under
// a mutex); drain() runs on the one writer thread and is the only caller of the MCAP writer.

#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/mcap/mcap.h"
#include "common/record/topic_codec.h"
#include "idl/alongside.h"

namespace alongside::recorder {

/// How long a ship stays in the scene after its last position, s of log time.
inline constexpr double kSceneKeepS = 60.0;

struct Options {
  /// Topics to record; empty: all six.
  std::vector<record::Topic> topics;
  /// Write the Foxglove channels (LocationFix per ship, SceneUpdate).
  bool foxglove = true;
  /// Log-time seconds between two SceneUpdates, > 0.
  double scene_period_s = 0.5;
  /// LocationFix channels at most (one per MMSI); ships beyond are in the scene only.
  std::size_t max_location_channels = 1000;
  /// Samples waiting for the writer thread at most; beyond, a sample is dropped and counted
  /// (never silently: Counts::dropped, logged by the shell).
  std::size_t queue_limit = 1'000'000;
};

/// Per topic.
struct TopicCounts {
  std::uint64_t received = 0;  ///< handed over by DDS
  std::uint64_t written = 0;   ///< given to the MCAP writer
  std::uint64_t dropped = 0;   ///< queue full
  std::uint64_t bytes = 0;     ///< serialized payload bytes written
};

struct Counts {
  std::map<record::Topic, TopicCounts> topics;
  std::uint64_t location_fixes = 0;
  std::uint64_t scene_updates = 0;
  std::uint64_t location_channels_refused = 0;  ///< ships beyond max_location_channels
  std::size_t queued = 0;
};

/// Where the Recorder writes: an mcap::Writer (one file) or an mcap::RotatingWriter, behind
/// one interface (the writer thread is its only user).
class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual std::uint16_t add_schema(std::string_view name, std::string_view encoding,
                                   std::string_view data) = 0;
  virtual std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                                    std::string_view message_encoding,
                                    const std::map<std::string, std::string>& metadata) = 0;
  virtual void add_metadata(std::string_view name,
                            const std::map<std::string, std::string>& kv) = 0;
  virtual void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                     std::uint64_t publish_time_ns, std::string_view data) = 0;
  virtual void flush() = 0;
  virtual void close() = 0;
  virtual std::vector<std::string> files() const = 0;
  virtual std::uint64_t bytes_written() const = 0;     ///< all files, on disk
  virtual std::uint64_t messages_written() const = 0;  ///< all files, in chunks on disk
};

/// LogSink over an mcap::Writer or mcap::RotatingWriter it owns.
template <typename W>
class SinkOf final : public LogSink {
 public:
  template <typename... Args>
  explicit SinkOf(Args&&... args) : w_(std::forward<Args>(args)...) {}
  std::uint16_t add_schema(std::string_view name, std::string_view encoding,
                           std::string_view data) override {
    return w_.add_schema(name, encoding, data);
  }
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata) override {
    return w_.add_channel(schema_id, topic, message_encoding, metadata);
  }
  void add_metadata(std::string_view name, const std::map<std::string, std::string>& kv) override {
    w_.add_metadata(name, kv);
  }
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, std::string_view data) override {
    w_.write(channel_id, sequence, log_time_ns, publish_time_ns, data);
  }
  void flush() override { w_.flush(); }
  void close() override { w_.close(); }
  std::vector<std::string> files() const override {
    if constexpr (std::is_same_v<W, mcap::Writer>) {
      return {w_.path()};
    } else {
      return w_.files();
    }
  }
  std::uint64_t bytes_written() const override { return w_.bytes_written(); }
  std::uint64_t messages_written() const override { return w_.messages_written(); }

 private:
  W w_;
};

class Recorder {
 public:
  /// Declares the schemas, channels and the "alongside.fleet" metadata on `writer` at once.
  /// @param fleet_metadata the fleet's figures (epoch_unix_ns, time_scale, ...), written as
  ///        they are, plus schema_version.
  /// @throws std::invalid_argument for scene_period_s <= 0; mcap::IoError from the writer.
  Recorder(LogSink& writer, const ais::LocalNedFrame& frame, Options options,
           std::map<std::string, std::string> fleet_metadata);

  /// Listener side, thread-safe: serializes the sample and queues it with its receive time.
  void on_sample(const dds::PositionReport& msg, std::int64_t log_time_ns);
  void on_sample(const dds::StaticVoyageData& msg, std::int64_t log_time_ns);
  void on_sample(const dds::OwnShipState& msg, std::int64_t log_time_ns);
  void on_sample(const dds::ThrustCommand& msg, std::int64_t log_time_ns);
  void on_sample(const dds::StationSetpoint& msg, std::int64_t log_time_ns);
  void on_sample(const dds::CoordinationStatus& msg, std::int64_t log_time_ns);

  /// Writer side, one thread: writes everything queued, in queue order, with the Foxglove
  /// messages it implies. @return samples written. @throws mcap::IoError (disk full, ...).
  std::size_t drain();

  Counts counts() const;
  bool records(record::Topic t) const;

 private:
  struct Pending {
    Pending(record::Topic t, std::int64_t log_ns, std::int64_t publish_ns, std::string b)
        : topic(t), log_time_ns(log_ns), publish_time_ns(publish_ns), bytes(std::move(b)) {}
    record::Topic topic;
    std::int64_t log_time_ns;
    std::int64_t publish_time_ns;
    std::string bytes;
    /// For the Foxglove channels: the ship and its position, AIS units, when the sample is a
    /// PositionReport or OwnShipState (n/a sentinels as on the wire).
    std::uint32_t mmsi = 0;
    double lat_deg = ais::kLatitudeNotAvailableDeg, lon_deg = ais::kLongitudeNotAvailableDeg;
    double heading_deg = ais::kHeadingNotAvailableDeg;
    std::optional<ais::StaticVoyageData> static_data;
    /// A CoordinationStatus's leader and vessel (the roles in the scene).
    std::optional<std::pair<std::uint32_t, std::uint32_t>> roles;
  };
  struct Ship {
    std::int64_t last_log_time_ns = 0;
    double lat_deg = 0.0, lon_deg = 0.0, heading_deg = 0.0;
    bool heading_valid = false;
    std::optional<ais::StaticVoyageData> static_data;
  };
  void enqueue(Pending p);
  /// PositionReport and OwnShipState: queued with the ship and its position (the Foxglove views).
  template <typename Msg>
  void on_position(record::Topic topic, const Msg& msg, std::int64_t log_time_ns);
  void write_foxglove(const Pending& p);
  void write_scene(std::int64_t log_time_ns);
  std::optional<std::uint16_t> location_channel(std::uint32_t mmsi);

  LogSink& writer_;
  const ais::LocalNedFrame& frame_;
  Options options_;
  std::map<record::Topic, std::uint16_t> channels_;
  std::map<std::uint16_t, std::uint32_t> sequence_;  ///< next MCAP sequence per channel

  mutable std::mutex mutex_;  ///< guards queue_ and counts_
  std::vector<Pending> queue_;
  Counts counts_;

  // Writer thread only.
  std::vector<Pending> batch_;
  std::uint16_t location_schema_ = 0, scene_schema_ = 0, scene_channel_ = 0;
  std::unordered_map<std::uint32_t, std::uint16_t> location_channels_;
  std::map<std::uint32_t, Ship> ships_;
  std::uint32_t leader_mmsi_ = 0, vessel_mmsi_ = 0;
  std::optional<std::int64_t> next_scene_ns_;
};

}  // namespace alongside::recorder
