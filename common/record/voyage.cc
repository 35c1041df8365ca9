// record::read_voyage and record::log_files (common/record/voyage.h): an MCAP log of
// alongside-record -> record::Voyage, through alongside::mcap::Reader (common/mcap/mcap.h) and
// the codecs of common/record/topic_codec.h.

#include "common/record/voyage.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

#include "common/dds/adapter.h"
#include "common/mcap/mcap.h"
#include "common/record/topic_codec.h"

namespace alongside::record {
namespace {

namespace fs = std::filesystem;

/// "CoordinationStatus" from "alongside.v1.CoordinationStatus".
std::string short_name(Topic t) {
  std::string_view n = topic_info(t).proto_name;
  return std::string(n.substr(n.rfind('.') + 1));
}

std::optional<int> parse_int(std::string_view s) {
  int v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

/// What read_voyage keeps per topic across the files of a log, for the aggregated notes.
struct TopicStats {
  /// (message type, field number, wire type) -> samples that had it.
  std::map<std::tuple<std::string, int, std::string>, std::uint64_t> skipped;
  /// The highest "schema_version" any of the topic's channels declared.
  std::optional<int> schema_version;
};

struct ParseFailures {
  std::uint64_t count = 0;
  std::string first;  ///< the first one, in full
};

class VoyageBuilder {
 public:
  explicit VoyageBuilder(Voyage& v) : voyage_(v) {}

  void read_file(const std::string& file) {
    mcap::Reader reader(file);  // throws FormatError naming the file
    schemas_.clear();
    channels_.clear();
    file_ = &file;
    mcap::Handlers h;
    h.on_schema = [this](const mcap::Schema& s) { schemas_[s.id] = s; };
    h.on_channel = [this](const mcap::Channel& c) { channels_[c.id] = resolve(c); };
    h.on_message = [this](const mcap::MessageView& m) { on_message(m); };
    h.on_metadata = [this](std::string_view name, const std::map<std::string, std::string>& kv) {
      if (name == "alongside.fleet") {
        for (const auto& [k, v] : kv) voyage_.fleet[k] = v;
      }
    };
    const mcap::ReadResult r = reader.read(h);
    for (const mcap::Problem& p : r.problems) {
      voyage_.notes.push_back(file + ": offset " + std::to_string(p.offset) + ": " + p.reason);
    }
    if (!r.complete && r.problems.empty()) {
      voyage_.notes.push_back(file + ": incomplete (no summary or footer)");
    }
  }

  void finish() {
    for (const auto& [channel, f] : parse_failures_) {
      std::string note = f.first;
      if (f.count > 1) note += " (and " + std::to_string(f.count - 1) + " more on this channel)";
      voyage_.notes.push_back(std::move(note));
    }
    for (const auto& [topic, stats] : stats_) {
      for (const auto& [key, samples] : stats.skipped) {
        const auto& [message, number, wire] = key;
        std::string note = short_name(topic) + ": ";
        if (stats.schema_version && *stats.schema_version > kSchemaVersion) {
          note += "newer schema version " + std::to_string(*stats.schema_version) + " (reader " +
                  std::to_string(kSchemaVersion) + "): ";
        } else {
          note += "unknown field (schema version " +
                  (stats.schema_version ? std::to_string(*stats.schema_version)
                                        : std::string("not declared")) +
                  ", reader " + std::to_string(kSchemaVersion) + "): ";
        }
        note += "field " + std::to_string(number);
        if (message != topic_info(topic).proto_name) note += " of " + message;
        note += " (" + wire + ") skipped in " + std::to_string(samples) + " samples";
        voyage_.notes.push_back(std::move(note));
      }
    }
    auto by_log_time = [](const auto& a, const auto& b) { return a.log_time_ns < b.log_time_ns; };
    std::stable_sort(voyage_.position_reports.begin(), voyage_.position_reports.end(), by_log_time);
    std::stable_sort(voyage_.static_voyage_data.begin(), voyage_.static_voyage_data.end(),
                     by_log_time);
    std::stable_sort(voyage_.own_ship_states.begin(), voyage_.own_ship_states.end(), by_log_time);
    std::stable_sort(voyage_.thrust_commands.begin(), voyage_.thrust_commands.end(), by_log_time);
    std::stable_sort(voyage_.station_setpoints.begin(), voyage_.station_setpoints.end(),
                     by_log_time);
    std::stable_sort(voyage_.coordination_statuses.begin(), voyage_.coordination_statuses.end(),
                     by_log_time);
  }

 private:
  struct ChannelState {
    mcap::Channel channel;
    std::optional<Topic> topic;  ///< nullopt: not an Alongside topic, skipped
  };

  ChannelState resolve(const mcap::Channel& c) {
    ChannelState st{c, std::nullopt};
    std::string schema_name = "(none)";
    std::string why;
    const auto s = schemas_.find(c.schema_id);
    if (c.schema_id == 0) {
      why = "no schema";
    } else if (s == schemas_.end()) {
      why = "schema id " + std::to_string(c.schema_id) + " not declared";
    } else {
      schema_name = s->second.name;
      const std::optional<Topic> t = topic_by_proto_name(s->second.name);
      if (!t) {
        why = "not an Alongside topic";
      } else if (s->second.encoding != "protobuf" || c.message_encoding != "protobuf") {
        why = "schema encoding \"" + s->second.encoding + "\", message encoding \"" +
              c.message_encoding + "\": not protobuf";
      } else {
        st.topic = t;
      }
    }
    if (st.topic) {
      if (auto v = c.metadata.find(std::string(kSchemaVersionKey)); v != c.metadata.end()) {
        const std::optional<int> version = parse_int(v->second);
        TopicStats& stats = stats_[*st.topic];
        if (version) {
          stats.schema_version = std::max(stats.schema_version.value_or(*version), *version);
        } else {
          note_once("channel " + std::to_string(c.id) + " topic " + c.topic + ": metadata " +
                    std::string(kSchemaVersionKey) + "=\"" + v->second + "\" is not a number");
        }
      }
    } else if (!(schema_name.rfind("foxglove.", 0) == 0 && c.topic.rfind("/alongside/", 0) == 0)) {
      // The recorder's own Foxglove views (/alongside/location/<mmsi>, /alongside/scene) are
      // derived from the topics read here: skipped without a note.
      note_once("channel " + std::to_string(c.id) + " topic " + c.topic + " schema " + schema_name +
                ": " + why + ", skipped");
    }
    return st;
  }

  /// Rotated files re-declare every channel: say each thing once, naming the first file.
  void note_once(const std::string& what) {
    if (said_.insert(what).second) voyage_.notes.push_back(*file_ + ": " + what);
  }

  template <typename Proto, typename Plain>
  void take(const mcap::MessageView& m, const ChannelState& st, std::vector<Stamped<Plain>>& out) {
    Proto proto;
    if (!proto.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) {
      ParseFailures& f = parse_failures_[{*file_, m.channel_id}];
      if (f.count++ == 0) {
        f.first = *file_ + ": offset " + std::to_string(m.offset) + ": channel " +
                  std::to_string(m.channel_id) + " (" + st.channel.topic + ") sequence " +
                  std::to_string(m.sequence) + ": " + std::to_string(m.data.size()) +
                  " bytes do not parse as " + std::string(topic_info(*st.topic).proto_name) +
                  ", sample skipped";
      }
      return;
    }
    // alongside.v1 messages are flat: no unknown fields at the top means none at all.
    if (!proto.GetReflection()->GetUnknownFields(proto).empty()) {
      for (const SkippedField& s : skipped_field_list(proto)) {
        ++stats_[*st.topic].skipped[{s.message, s.number, s.wire_type}];
      }
    }
    out.push_back({static_cast<std::int64_t>(m.log_time_ns),
                   static_cast<std::int64_t>(m.publish_time_ns), dds::to_plain(from_proto(proto))});
  }

  void on_message(const mcap::MessageView& m) {
    const auto it = channels_.find(m.channel_id);
    if (it == channels_.end()) {
      note_once("channel " + std::to_string(m.channel_id) +
                ": messages on an undeclared channel, skipped");
      return;
    }
    const ChannelState& st = it->second;
    if (!st.topic) return;
    switch (*st.topic) {
      case Topic::kPositionReport:
        take<v1::PositionReport>(m, st, voyage_.position_reports);
        return;
      case Topic::kStaticVoyageData:
        take<v1::StaticVoyageData>(m, st, voyage_.static_voyage_data);
        return;
      case Topic::kOwnShipState:
        take<v1::OwnShipState>(m, st, voyage_.own_ship_states);
        return;
      case Topic::kThrustCommand:
        take<v1::ThrustCommand>(m, st, voyage_.thrust_commands);
        return;
      case Topic::kStationSetpoint:
        take<v1::StationSetpoint>(m, st, voyage_.station_setpoints);
        return;
      case Topic::kCoordinationStatus:
        take<v1::CoordinationStatus>(m, st, voyage_.coordination_statuses);
        return;
    }
  }

  Voyage& voyage_;
  const std::string* file_ = nullptr;
  std::unordered_map<std::uint16_t, mcap::Schema> schemas_;
  std::unordered_map<std::uint16_t, ChannelState> channels_;
  std::map<Topic, TopicStats> stats_;
  std::map<std::pair<std::string, std::uint16_t>, ParseFailures> parse_failures_;
  std::set<std::string> said_;
};

std::string rotated_name(const std::string& stem, std::size_t i) {
  std::string n = std::to_string(i);
  if (n.size() < 3) n.insert(0, 3 - n.size(), '0');
  return stem + "_" + n + ".mcap";
}

}  // namespace

std::vector<std::string> log_files(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    std::vector<std::string> files;
    for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
      if (e.is_regular_file(ec) && e.path().extension() == ".mcap") {
        files.push_back(e.path().string());
      }
    }
    if (ec) throw std::runtime_error("log " + path + ": cannot list directory: " + ec.message());
    if (files.empty()) throw std::runtime_error("log " + path + ": no .mcap file in directory");
    std::sort(files.begin(), files.end());
    return files;
  }
  if (fs::exists(path, ec)) return {path};
  std::string stem = path;
  if (stem.size() > 5 && stem.ends_with(".mcap")) stem.resize(stem.size() - 5);
  std::vector<std::string> files;
  for (std::size_t i = 0; fs::exists(rotated_name(stem, i), ec); ++i) {
    files.push_back(rotated_name(stem, i));
  }
  if (files.empty()) {
    throw std::runtime_error("log " + path + ": no such file, directory or rotated set (" +
                             rotated_name(stem, 0) + ")");
  }
  return files;
}

Voyage read_voyage(const std::string& path) {
  const std::vector<std::string> files = log_files(path);
  Voyage voyage;
  VoyageBuilder builder(voyage);
  std::size_t opened = 0;
  for (const std::string& file : files) {
    try {
      builder.read_file(file);
      ++opened;
    } catch (const mcap::FormatError& e) {
      if (files.size() == 1) throw;
      voyage.notes.push_back(std::string(e.what()) + " (file skipped)");
    }
  }
  if (opened == 0) {
    throw std::runtime_error("log " + path + ": none of its " + std::to_string(files.size()) +
                             " files is a readable MCAP file");
  }
  builder.finish();
  return voyage;
}

}  // namespace alongside::record
