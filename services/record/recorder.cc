#include "services/record/recorder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "common/dds/adapter.h"
#include "common/record/foxglove.h"

namespace alongside::recorder {
namespace {

constexpr const char* kLocationTopicPrefix = "/alongside/location/";
constexpr const char* kSceneTopic = "/alongside/scene";
/// The frame of the LocationFix messages (WGS84; Foxglove's Map panel ignores it).
constexpr const char* kLocationFrame = "wgs84";

bool known_position(double lat_deg, double lon_deg) {
  return std::isfinite(lat_deg) && std::isfinite(lon_deg) && std::abs(lat_deg) <= 90.0 &&
         std::abs(lon_deg) <= 180.0;
}

template <typename Proto>
std::string serialized(const Proto& p) {
  std::string out;
  p.SerializeToString(&out);
  return out;
}

}  // namespace

Recorder::Recorder(LogSink& writer, const ais::LocalNedFrame& frame, Options options,
                   std::map<std::string, std::string> fleet_metadata)
    : writer_(writer), frame_(frame), options_(std::move(options)) {
  if (!(options_.scene_period_s > 0.0) || !std::isfinite(options_.scene_period_s)) {
    throw std::invalid_argument("scene_period_s must be > 0 s");
  }
  if (options_.topics.empty()) {
    for (const record::TopicInfo& t : record::topics()) options_.topics.push_back(t.topic);
  }
  fleet_metadata["schema_version"] = std::to_string(record::kSchemaVersion);
  writer_.add_metadata("alongside.fleet", fleet_metadata);
  for (const record::TopicInfo& t : record::topics()) {
    if (!records(t.topic)) continue;
    const std::uint16_t schema =
        writer_.add_schema(t.proto_name, "protobuf", record::descriptor_set(t.topic));
    const std::uint16_t channel =
        writer_.add_channel(schema, t.dds_topic, "protobuf",
                            {{"schema_version", std::to_string(record::kSchemaVersion)},
                             {"dds_topic", std::string(t.dds_topic)}});
    channels_[t.topic] = channel;
    counts_.topics[t.topic] = {};
  }
  if (options_.foxglove) {
    location_schema_ =
        writer_.add_schema("foxglove.LocationFix", "protobuf",
                           record::descriptor_set(foxglove::LocationFix::descriptor()));
    scene_schema_ = writer_.add_schema("foxglove.SceneUpdate", "protobuf",
                                       record::descriptor_set(foxglove::SceneUpdate::descriptor()));
    scene_channel_ = writer_.add_channel(scene_schema_, kSceneTopic, "protobuf", {});
  }
}

bool Recorder::records(record::Topic t) const {
  return std::find(options_.topics.begin(), options_.topics.end(), t) != options_.topics.end();
}

template <typename Msg>
void Recorder::on_position(record::Topic topic, const Msg& msg, std::int64_t log_time_ns) {
  if (!records(topic)) return;
  Pending p(topic, log_time_ns, msg.source_time_ns(), serialized(record::to_proto(msg)));
  p.mmsi = msg.mmsi();
  p.lat_deg = msg.latitude_deg();
  p.lon_deg = msg.longitude_deg();
  p.heading_deg = msg.true_heading_deg();
  enqueue(std::move(p));
}

void Recorder::enqueue(Pending p) {
  std::lock_guard<std::mutex> lock(mutex_);
  TopicCounts& c = counts_.topics[p.topic];
  ++c.received;
  if (queue_.size() >= options_.queue_limit) {
    ++c.dropped;
    return;
  }
  queue_.push_back(std::move(p));
}

void Recorder::on_sample(const dds::PositionReport& msg, std::int64_t log_time_ns) {
  on_position(record::Topic::kPositionReport, msg, log_time_ns);
}

void Recorder::on_sample(const dds::StaticVoyageData& msg, std::int64_t log_time_ns) {
  if (!records(record::Topic::kStaticVoyageData)) return;
  Pending p(record::Topic::kStaticVoyageData, log_time_ns, msg.source_time_ns(),
            serialized(record::to_proto(msg)));
  p.static_data = dds::to_plain(msg);
  enqueue(std::move(p));
}

void Recorder::on_sample(const dds::OwnShipState& msg, std::int64_t log_time_ns) {
  on_position(record::Topic::kOwnShipState, msg, log_time_ns);
}

void Recorder::on_sample(const dds::ThrustCommand& msg, std::int64_t log_time_ns) {
  if (!records(record::Topic::kThrustCommand)) return;
  enqueue(Pending(record::Topic::kThrustCommand, log_time_ns, msg.source_time_ns(),
                  serialized(record::to_proto(msg))));
}

void Recorder::on_sample(const dds::StationSetpoint& msg, std::int64_t log_time_ns) {
  if (!records(record::Topic::kStationSetpoint)) return;
  enqueue(Pending(record::Topic::kStationSetpoint, log_time_ns, msg.source_time_ns(),
                  serialized(record::to_proto(msg))));
}

void Recorder::on_sample(const dds::CoordinationStatus& msg, std::int64_t log_time_ns) {
  if (!records(record::Topic::kCoordinationStatus)) return;
  Pending p(record::Topic::kCoordinationStatus, log_time_ns, msg.source_time_ns(),
            serialized(record::to_proto(msg)));
  p.roles = std::pair{msg.leader_mmsi(), msg.vessel_mmsi()};
  enqueue(std::move(p));
}

std::size_t Recorder::drain() {
  batch_.clear();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    batch_.swap(queue_);
  }
  std::size_t written = 0;
  for (const Pending& p : batch_) {
    const std::uint16_t channel = channels_.at(p.topic);
    const std::uint32_t seq = sequence_[channel]++;
    writer_.write(
        channel, seq, static_cast<std::uint64_t>(std::max<std::int64_t>(0, p.log_time_ns)),
        static_cast<std::uint64_t>(std::max<std::int64_t>(0, p.publish_time_ns)), p.bytes);
    ++written;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      TopicCounts& c = counts_.topics[p.topic];
      ++c.written;
      c.bytes += p.bytes.size();
    }
    if (options_.foxglove) write_foxglove(p);
  }
  return written;
}

std::optional<std::uint16_t> Recorder::location_channel(std::uint32_t mmsi) {
  if (auto it = location_channels_.find(mmsi); it != location_channels_.end()) return it->second;
  if (location_channels_.size() >= options_.max_location_channels) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++counts_.location_channels_refused;
    return std::nullopt;
  }
  const std::uint16_t ch =
      writer_.add_channel(location_schema_, kLocationTopicPrefix + std::to_string(mmsi), "protobuf",
                          {{"mmsi", std::to_string(mmsi)}});
  location_channels_.emplace(mmsi, ch);
  return ch;
}

void Recorder::write_foxglove(const Pending& p) {
  if (p.roles) {
    leader_mmsi_ = p.roles->first;
    vessel_mmsi_ = p.roles->second;
  }
  if (p.static_data) ships_[p.static_data->mmsi].static_data = p.static_data;
  if (p.topic == record::Topic::kPositionReport || p.topic == record::Topic::kOwnShipState) {
    if (known_position(p.lat_deg, p.lon_deg)) {
      Ship& ship = ships_[p.mmsi];
      ship.last_log_time_ns = p.log_time_ns;
      ship.lat_deg = p.lat_deg;
      ship.lon_deg = p.lon_deg;
      ship.heading_valid = p.heading_deg >= 0.0 && p.heading_deg < 360.0;
      ship.heading_deg = ship.heading_valid ? p.heading_deg : 0.0;
      if (const std::optional<foxglove::LocationFix> fix =
              record::location_fix(p.lat_deg, p.lon_deg, p.publish_time_ns, kLocationFrame)) {
        if (const std::optional<std::uint16_t> ch = location_channel(p.mmsi)) {
          const std::string bytes = serialized(*fix);
          writer_.write(*ch, sequence_[*ch]++,
                        static_cast<std::uint64_t>(std::max<std::int64_t>(0, p.log_time_ns)),
                        static_cast<std::uint64_t>(std::max<std::int64_t>(0, p.publish_time_ns)),
                        bytes);
          std::lock_guard<std::mutex> lock(mutex_);
          ++counts_.location_fixes;
        }
      }
    }
  }
  const auto period_ns = static_cast<std::int64_t>(std::llround(options_.scene_period_s * 1e9));
  if (!next_scene_ns_) next_scene_ns_ = p.log_time_ns;
  if (p.log_time_ns >= *next_scene_ns_) {
    write_scene(p.log_time_ns);
    while (*next_scene_ns_ <= p.log_time_ns) *next_scene_ns_ += period_ns;
  }
}

void Recorder::write_scene(std::int64_t log_time_ns) {
  const auto keep_ns = static_cast<std::int64_t>(kSceneKeepS * 1e9);
  std::vector<record::ScenePose> poses;
  for (auto it = ships_.begin(); it != ships_.end();) {
    const Ship& ship = it->second;
    if (ship.last_log_time_ns == 0) {  // static data only, no position yet
      ++it;
      continue;
    }
    if (log_time_ns - ship.last_log_time_ns > keep_ns) {
      it = ships_.erase(it);
      continue;
    }
    record::ScenePose pose;
    pose.mmsi = it->first;
    const Eigen::Vector2d ne = frame_.to_ned_2d(ais::GeoPoint{ship.lat_deg, ship.lon_deg});
    pose.north_m = ne.x();
    pose.east_m = ne.y();
    pose.heading_rad = ship.heading_valid ? ship.heading_deg * M_PI / 180.0
                                          : std::numeric_limits<double>::quiet_NaN();
    pose.source_time_ns = log_time_ns;
    if (ship.static_data) {
      pose.name = ship.static_data->name;
      if (const std::optional<ais::HullGeometry> hull = ais::hull_geometry(*ship.static_data)) {
        pose.length_m = hull->length_m;
        pose.beam_m = hull->beam_m;
        pose.to_bow_m = ship.static_data->to_bow_m;
        pose.to_port_m = ship.static_data->to_port_m;
      }
    }
    pose.role = it->first == leader_mmsi_   ? record::SceneRole::kLeader
                : it->first == vessel_mmsi_ ? record::SceneRole::kVessel
                                            : record::SceneRole::kTraffic;
    poses.push_back(std::move(pose));
    ++it;
  }
  const std::string bytes = serialized(record::scene_update(poses));
  writer_.write(scene_channel_, sequence_[scene_channel_]++,
                static_cast<std::uint64_t>(std::max<std::int64_t>(0, log_time_ns)),
                static_cast<std::uint64_t>(std::max<std::int64_t>(0, log_time_ns)), bytes);
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.scene_updates;
}

Counts Recorder::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Counts c = counts_;
  c.queued = queue_.size();
  return c;
}

}  // namespace alongside::recorder
