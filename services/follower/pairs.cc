// The pairs file and the checks between pairs of one leader (pairs.h).
#include "services/follower/pairs.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "services/follower/pairs.pb.h"

namespace alongside::follower {

namespace {

namespace pb = google::protobuf;

/// The parser's first error, 1-based, with its message.
class FirstError : public pb::io::ErrorCollector {
 public:
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (!message_.empty()) return;
    line_ = line + 1;
    column_ = column + 1;
    message_ = message;
  }
  int line_ = 0, column_ = 0;
  std::string message_;
};

bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 32) return false;
  return std::all_of(n.begin(), n.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '-';
  });
}

bool valid_mmsi(std::uint32_t m) { return m >= 100'000'000U && m <= 999'999'999U; }

}  // namespace

std::string_view leader_source_name(LeaderSource s) {
  return s == LeaderSource::kVessel ? "vessel" : "report";
}

PairsSpec parse_pairs(const std::string& text, const std::string& path) {
  follower_pairs::PairsFile file;
  pb::TextFormat::ParseInfoTree tree;
  FirstError error;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&error);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &file)) {
    throw std::invalid_argument(path + ":" + std::to_string(error.line_) + ": " + error.message_ +
                                " (column " + std::to_string(error.column_) + ")");
  }
  const pb::FieldDescriptor* pair_field =
      follower_pairs::PairsFile::descriptor()->FindFieldByName("pair");
  const auto line_of_pair = [&](int i) {
    const pb::TextFormat::ParseLocation loc = tree.GetLocation(pair_field, i);
    return loc.line >= 0 ? loc.line + 1 : 0;
  };
  PairsSpec spec;
  if (file.has_min_separation_m()) {
    if (!std::isfinite(file.min_separation_m()) || !(file.min_separation_m() > 0.0)) {
      throw std::invalid_argument(path + ": min_separation_m: must be > 0 m and finite, got " +
                                  std::to_string(file.min_separation_m()));
    }
    spec.min_separation_m = file.min_separation_m();
  }
  if (file.pair_size() == 0) {
    throw std::invalid_argument(path + ": no pair (at least one `pair { ... }` is needed)");
  }
  std::set<std::string> names;
  std::map<std::uint32_t, std::string> vessels;  // vessel MMSI -> pair
  for (int i = 0; i < file.pair_size(); ++i) {
    const follower_pairs::Pair& p = file.pair(i);
    PairSpec s;
    s.line = line_of_pair(i);
    const std::string where = path + ":" + std::to_string(s.line) + ": pair '" + p.name() + "' ";
    if (!valid_name(p.name())) {
      throw std::invalid_argument(where + "name: must be 1-32 characters of [A-Za-z0-9_.-]");
    }
    if (!names.insert(p.name()).second) {
      throw std::invalid_argument(where + "name: given to an earlier pair too");
    }
    if (!valid_mmsi(p.leader_mmsi())) {
      throw std::invalid_argument(where + "leader_mmsi: must have 9 digits, got " +
                                  std::to_string(p.leader_mmsi()));
    }
    if (!valid_mmsi(p.vessel_mmsi())) {
      throw std::invalid_argument(where + "vessel_mmsi: must have 9 digits, got " +
                                  std::to_string(p.vessel_mmsi()));
    }
    if (p.leader_mmsi() == p.vessel_mmsi()) {
      throw std::invalid_argument(where + "vessel_mmsi: the same as leader_mmsi (" +
                                  std::to_string(p.vessel_mmsi()) + ")");
    }
    if (auto [it, fresh] = vessels.emplace(p.vessel_mmsi(), p.name()); !fresh) {
      throw std::invalid_argument(where + "vessel_mmsi: " + std::to_string(p.vessel_mmsi()) +
                                  " is pair '" + it->second +
                                  "''s vessel already (two controllers for one ship)");
    }
    s.name = p.name();
    s.leader_mmsi = p.leader_mmsi();
    s.vessel_mmsi = p.vessel_mmsi();
    s.leader_source = p.leader_source() == follower_pairs::LEADER_SOURCE_VESSEL
                          ? LeaderSource::kVessel
                          : LeaderSource::kReport;
    s.config = p.config();
    s.sets.assign(p.set().begin(), p.set().end());
    spec.pairs.push_back(std::move(s));
  }
  // Convoy cycles: follow each pair's leader to the pair whose vessel it is.
  std::map<std::uint32_t, std::size_t> by_vessel;
  for (std::size_t i = 0; i < spec.pairs.size(); ++i) by_vessel[spec.pairs[i].vessel_mmsi] = i;
  for (std::size_t start = 0; start < spec.pairs.size(); ++start) {
    std::vector<std::size_t> chain{start};
    std::size_t at = start;
    while (true) {
      const auto next = by_vessel.find(spec.pairs[at].leader_mmsi);
      if (next == by_vessel.end()) break;
      at = next->second;
      if (at == start) {
        std::string names_text;
        for (const std::size_t c : chain) names_text += "'" + spec.pairs[c].name + "' -> ";
        names_text += "'" + spec.pairs[start].name + "'";
        throw std::invalid_argument(path + ":" + std::to_string(spec.pairs[start].line) +
                                    ": pair '" + spec.pairs[start].name +
                                    "' leader_mmsi: the pairs lead each other in a circle (" +
                                    names_text + "): a convoy needs a leader of its own");
      }
      if (std::find(chain.begin(), chain.end(), at) != chain.end()) break;  // another's cycle
      chain.push_back(at);
    }
  }
  return spec;
}

PairsSpec load_pairs(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_pairs(text.str(), path);
}

Eigen::Vector2d station_position_b(const control::ReferenceOffset& s) {
  return s.distance_m * Eigen::Vector2d(std::cos(s.bearing_rad), std::sin(s.bearing_rad));
}

double station_distance_m(const control::ReferenceOffset& a, const control::ReferenceOffset& b) {
  return (station_position_b(a) - station_position_b(b)).norm();
}

std::vector<StationConflict> station_conflicts(
    const std::vector<std::uint32_t>& leaders,
    const std::vector<control::ReferenceOffset>& stations, double min_separation_m) {
  std::vector<StationConflict> out;
  for (std::size_t a = 0; a < stations.size(); ++a) {
    for (std::size_t b = a + 1; b < stations.size(); ++b) {
      if (leaders[a] != leaders[b]) continue;
      const double d = station_distance_m(stations[a], stations[b]);
      if (d < min_separation_m) out.push_back(StationConflict{a, b, d});
    }
  }
  return out;
}

std::vector<Nearest> nearest_of_same_leader(const std::vector<VesselFix>& fixes,
                                            std::int64_t now_unix_ns, std::int64_t max_age_ns) {
  std::vector<Nearest> out(fixes.size());
  std::map<std::uint32_t, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const VesselFix& f = fixes[i];
    if (f.position_n && now_unix_ns - f.source_time_ns <= max_age_ns) {
      groups[f.leader_mmsi].push_back(i);
    }
  }
  for (const auto& [leader, members] : groups) {
    for (const std::size_t i : members) {
      for (const std::size_t j : members) {
        if (i == j) continue;
        const double d = (*fixes[i].position_n - *fixes[j].position_n).norm();
        if (out[i].vessel_mmsi == 0 || d < out[i].distance_m) {
          out[i] = Nearest{fixes[j].vessel_mmsi, d};
        }
      }
    }
  }
  return out;
}

std::optional<std::string> check_station_against(const control::ReferenceOffset& candidate,
                                                 const std::vector<NamedStation>& others,
                                                 double min_separation_m) {
  for (const NamedStation& o : others) {
    const double d = station_distance_m(candidate, o.station);
    if (d < min_separation_m) {
      std::ostringstream why;
      why.precision(3);
      why << "station d=" << candidate.distance_m << " m bearing=" << candidate.bearing_rad
          << " rad would be " << d << " m from pair '" << o.pair
          << "''s station d=" << o.station.distance_m << " m bearing=" << o.station.bearing_rad
          << " rad, under the pairs' min_separation_m " << min_separation_m << " m";
      return why.str();
    }
  }
  return std::nullopt;
}

}  // namespace alongside::follower
