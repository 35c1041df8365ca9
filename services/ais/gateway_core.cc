#include "services/ais/gateway_core.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "common/ais/validate.h"
#include "common/nmea/ais_time.h"

namespace alongside::gateway {
namespace {

std::string quoted(std::string_view option, std::string_view value) {
  return std::string(option) + " '" + std::string(value) + "'";
}

/// Parses the MMSIs of `text` (commas, whitespace, '#' comments). `where` names the source.
void parse_mmsi_list(std::string_view option, std::string_view where, std::string_view text,
                     std::set<std::uint32_t>& into) {
  std::istringstream lines{std::string(text)};
  std::string line;
  int line_no = 0;
  while (std::getline(lines, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    for (char& c : line) {
      if (c == ',' || std::isspace(static_cast<unsigned char>(c))) c = ' ';
    }
    std::istringstream words(line);
    std::string word;
    while (words >> word) {
      std::uint32_t mmsi = 0;
      const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), mmsi);
      if (ec != std::errc() || end != word.data() + word.size() || !ais::is_valid_mmsi(mmsi)) {
        throw ConfigError(quoted(option, where) +
                          (line_no > 1 ? " line " + std::to_string(line_no) : std::string()) +
                          ": '" + word + "' is not an MMSI (9 digits, 100000000-999999999)");
      }
      into.insert(mmsi);
    }
  }
}

void parse_mmsi_entries(std::string_view option, const std::vector<std::string>& entries,
                        std::set<std::uint32_t>& into) {
  for (const std::string& e : entries) {
    if (!e.empty() && e.front() == '@') {
      const std::string path = e.substr(1);
      std::ifstream in(path);
      if (!in) throw ConfigError(quoted(option, e) + ": cannot read file " + path);
      std::stringstream s;
      s << in.rdbuf();
      parse_mmsi_list(option, e, s.str(), into);
    } else {
      parse_mmsi_list(option, e, e, into);
    }
  }
}

/// Static data equal but for the stamp and the counter.
bool same_content(ais::StaticVoyageData a, ais::StaticVoyageData b) {
  a.sequence_number = b.sequence_number = 0;
  a.source_time_ns = b.source_time_ns = 0;
  return a == b;
}

}  // namespace

std::string_view scheme_name(Scheme s) {
  switch (s) {
    case Scheme::kUdp:
      return "udp";
    case Scheme::kTcp:
      return "tcp";
    case Scheme::kTcpListen:
      return "tcp-listen";
    case Scheme::kFile:
      return "file";
  }
  return "?";
}

Endpoint parse_endpoint(std::string_view option, std::string_view value, bool is_output) {
  Endpoint ep;
  ep.text = std::string(value);
  const auto sep = value.find("://");
  if (sep == std::string_view::npos) {
    throw ConfigError(quoted(option, value) +
                      ": not a URL (expected udp://HOST:PORT, tcp://HOST:PORT, "
                      "tcp-listen://HOST:PORT or file://PATH)");
  }
  std::string scheme(value.substr(0, sep));
  std::transform(scheme.begin(), scheme.end(), scheme.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const std::string_view rest = value.substr(sep + 3);
  if (scheme == "udp") {
    ep.scheme = Scheme::kUdp;
  } else if (scheme == "tcp") {
    ep.scheme = Scheme::kTcp;
  } else if (scheme == "tcp-listen") {
    ep.scheme = Scheme::kTcpListen;
  } else if (scheme == "file") {
    ep.scheme = Scheme::kFile;
  } else {
    throw ConfigError(quoted(option, value) + ": unknown scheme '" + scheme +
                      "' (expected udp, tcp, tcp-listen or file)");
  }
  if (is_output && ep.scheme == Scheme::kTcp) {
    throw ConfigError(quoted(option, value) +
                      ": tcp:// is not an output scheme (use tcp-listen://HOST:PORT, which chart "
                      "plotters connect to, udp://HOST:PORT or file://PATH)");
  }
  if (ep.scheme == Scheme::kFile) {
    ep.path = std::string(rest);
    if (ep.path.empty()) throw ConfigError(quoted(option, value) + ": empty file path");
    namespace fs = std::filesystem;
    std::error_code ec;
    if (is_output) {
      const fs::path parent = fs::path(ep.path).parent_path();
      if (!parent.empty() && !fs::is_directory(parent, ec)) {
        throw ConfigError(quoted(option, value) + ": directory " + parent.string() +
                          " does not exist");
      }
    } else {
      if (!fs::is_regular_file(ep.path, ec)) {
        throw ConfigError(quoted(option, value) + ": no such file " + ep.path);
      }
      std::ifstream probe(ep.path);
      if (!probe) throw ConfigError(quoted(option, value) + ": cannot read " + ep.path);
    }
    return ep;
  }
  // HOST:PORT, HOST may be [v6].
  std::string_view host, port;
  if (!rest.empty() && rest.front() == '[') {
    const auto close = rest.find(']');
    if (close == std::string_view::npos || close + 1 >= rest.size() || rest[close + 1] != ':') {
      throw ConfigError(quoted(option, value) + ": expected [ADDRESS]:PORT");
    }
    host = rest.substr(1, close - 1);
    port = rest.substr(close + 2);
  } else {
    const auto colon = rest.rfind(':');
    if (colon == std::string_view::npos) {
      throw ConfigError(quoted(option, value) + ": missing :PORT (expected " + scheme +
                        "://HOST:PORT)");
    }
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
  }
  if (host.empty()) throw ConfigError(quoted(option, value) + ": empty host");
  if (port.empty() || !std::all_of(port.begin(), port.end(),
                                   [](unsigned char c) { return std::isdigit(c) != 0; })) {
    throw ConfigError(quoted(option, value) + ": port '" + std::string(port) + "' is not a number");
  }
  unsigned long p = 0;
  if (port.size() > 5 || (p = std::stoul(std::string(port))) > 65535) {
    throw ConfigError(quoted(option, value) + ": port " + std::string(port) +
                      " out of range 0-65535");
  }
  const bool binds = ep.scheme == Scheme::kTcpListen || (ep.scheme == Scheme::kUdp && !is_output);
  if (p == 0 && !binds) {
    throw ConfigError(quoted(option, value) +
                      ": port 0 is only for listening (tcp-listen://, "
                      "udp:// input); give the port to " +
                      (is_output ? "send to" : "connect to"));
  }
  ep.host = std::string(host);
  ep.port = static_cast<std::uint16_t>(p);
  return ep;
}

MmsiFilter MmsiFilter::from_options(const std::vector<std::string>& allow,
                                    const std::vector<std::string>& deny) {
  MmsiFilter f;
  parse_mmsi_entries("--allow-mmsi", allow, f.allow_);
  parse_mmsi_entries("--deny-mmsi", deny, f.deny_);
  return f;
}

bool MmsiFilter::passes(std::uint32_t mmsi) const {
  if (deny_.count(mmsi) != 0) return false;
  return allow_.empty() || allow_.count(mmsi) != 0;
}

std::int64_t refine_with_utc_second(std::int64_t reference_ns, std::uint8_t utc_second, int max_s) {
  if (max_s <= 0) return reference_ns;
  return nmea::ais_fix_time_ns(reference_ns, utc_second, std::min(max_s, 59))
      .value_or(reference_ns);
}

std::int64_t ReplayTimeline::recorded_time(std::optional<std::int64_t> tag_time_ns,
                                           bool starts_message) {
  std::int64_t t = 0;
  if (tag_time_ns) {
    if (!first_recorded_) first_recorded_ = *tag_time_ns;
    t = *tag_time_ns + loop_shift_ns_;
  } else if (last_recorded_) {
    t = *last_recorded_ + (starts_message ? interval_ns_ : 0);
  } else {
    first_recorded_ = 0;
    t = 0;
  }
  if (restarted_ && !tag_time_ns && last_recorded_) t = *last_recorded_ + interval_ns_;
  restarted_ = false;
  last_recorded_ = t;
  return t;
}

std::int64_t ReplayTimeline::due(std::int64_t recorded_ns, std::int64_t now_ns) {
  if (!offset_) offset_ = now_ns - recorded_ns;
  return recorded_ns + *offset_;
}

void ReplayTimeline::restart() {
  if (last_recorded_ && first_recorded_) {
    // The next pass's first tag time lands one interval after this pass's last line.
    loop_shift_ns_ = *last_recorded_ + interval_ns_ - *first_recorded_;
  }
  restarted_ = true;
}

std::optional<std::uint64_t> LogLimiter::should_log(const std::string& key, std::int64_t now_ns) {
  auto [it, inserted] = entries_.try_emplace(key);
  Entry& e = it->second;
  if (inserted || now_ns - e.last_ns >= period_ns_) {
    const std::uint64_t suppressed = e.suppressed;
    e.last_ns = now_ns;
    e.suppressed = 0;
    return suppressed;
  }
  ++e.suppressed;
  return std::nullopt;
}

// ---- SelfEcho ----------------------------------------------------------------------------------

namespace {
void remember(std::deque<std::pair<std::uint64_t, std::int64_t>>& q,
              std::pair<std::uint64_t, std::int64_t> key, std::size_t keep) {
  q.push_back(key);
  while (q.size() > keep) q.pop_front();
}
}  // namespace

void SelfEcho::published_position(const ais::PositionReport& r) {
  remember(positions_[r.mmsi], {r.sequence_number, r.source_time_ns}, kKeep);
}
void SelfEcho::published_static(const ais::StaticVoyageData& d) {
  remember(statics_[d.mmsi], {d.sequence_number, d.source_time_ns}, kKeep);
}
bool SelfEcho::is_echo(const ais::PositionReport& r) const {
  const auto it = positions_.find(r.mmsi);
  if (it == positions_.end()) return false;
  const Key k{r.sequence_number, r.source_time_ns};
  return std::find(it->second.begin(), it->second.end(), k) != it->second.end();
}
bool SelfEcho::is_echo(const ais::StaticVoyageData& d) const {
  const auto it = statics_.find(d.mmsi);
  if (it == statics_.end()) return false;
  const Key k{d.sequence_number, d.source_time_ns};
  return std::find(it->second.begin(), it->second.end(), k) != it->second.end();
}

// ---- Inbound -----------------------------------------------------------------------------------

InboundResult Inbound::handle(const nmea::AisMessage& msg, std::int64_t reference_ns,
                              std::int64_t now_ns, InputCounters& counters, std::int64_t shift_ns,
                              bool refine) {
  InboundResult out;
  if (!options_.filter.passes(msg.mmsi)) {
    ++counters.filtered;
    out.dropped = "filtered";
    return out;
  }
  if (msg.position) {
    ais::PositionReport r = *msg.position;
    r.mmsi = msg.mmsi;
    r.source_time_ns =
        (refine ? refine_with_utc_second(reference_ns, r.utc_second, options_.utc_refine_max_s)
                : reference_ns) +
        shift_ns;
    std::uint64_t& seq = next_seq_[msg.mmsi];
    r.sequence_number = seq;
    if (const ais::Validation v = ais::validate(r); !v) {
      ++counters.invalid;
      out.dropped = v.error().message();
    } else {
      ++seq;
      ++counters.positions;
      echo_.published_position(r);
      out.position = r;
    }
  }
  if (msg.static_data && msg.static_part != nmea::AisMessage::StaticPart::kNone) {
    ++counters.static_parts;
    auto [it, inserted] = statics_.try_emplace(msg.mmsi);
    Static& s = it->second;
    ais::StaticVoyageData candidate = s.merged;
    nmea::merge_static(msg, candidate);
    candidate.mmsi = msg.mmsi;
    candidate.ais_class = msg.type == 5 ? ais::AisClass::kA : ais::AisClass::kB;
    candidate.sequence_number = s.next_seq;
    candidate.source_time_ns = reference_ns + shift_ns;
    if (const ais::Validation v = ais::validate(candidate); !v) {
      ++counters.invalid;
      if (out.dropped.empty()) out.dropped = v.error().message();
      if (inserted) statics_.erase(it);
      return out;
    }
    s.merged = candidate;
    if (!s.published || !same_content(*s.published, candidate)) {
      ++s.next_seq;
      s.published = candidate;
      s.published_ns = now_ns;
      ++counters.statics;
      echo_.published_static(candidate);
      out.static_data = candidate;
    }
  }
  return out;
}

std::vector<ais::StaticVoyageData> Inbound::due_statics(std::int64_t now_ns) {
  std::vector<ais::StaticVoyageData> out;
  if (options_.static_republish_ns <= 0) return out;
  for (auto& [mmsi, s] : statics_) {
    if (!s.published || now_ns - s.published_ns < options_.static_republish_ns) continue;
    ais::StaticVoyageData d = s.merged;
    d.sequence_number = s.next_seq++;
    d.source_time_ns = now_ns;
    s.published = d;
    s.published_ns = now_ns;
    echo_.published_static(d);
    out.push_back(std::move(d));
  }
  return out;
}

// ---- Outbound ----------------------------------------------------------------------------------

nmea::EncodeOptions Outbound::encode_options(bool own, std::int64_t time_ns) {
  nmea::EncodeOptions o;
  o.talker = options_.talker;
  o.own_ship = own;
  o.channel = 'A';
  o.sequential_id = sequential_id_;
  if (options_.tag_blocks && time_ns > 0) o.tag_time_ns = time_ns;
  return o;
}

std::vector<std::string> Outbound::position_sentences(const ais::PositionReport& r, bool own,
                                                      std::int64_t now_ns) {
  if (options_.rate_limit_ns > 0) {
    const auto it = last_position_ns_.find(r.mmsi);
    if (it != last_position_ns_.end() && now_ns - it->second < options_.rate_limit_ns) {
      ++counters_.rate_limited;
      return {};
    }
  }
  if (const ais::Validation v = ais::validate(r); !v) {
    ++counters_.invalid;
    last_error_ = v.error().message();
    return {};
  }
  ais::Result<std::vector<std::string>> s =
      nmea::encode_position(r, encode_options(own, r.source_time_ns));
  if (!s) {
    ++counters_.invalid;
    last_error_ = s.error().message();
    return {};
  }
  last_position_ns_[r.mmsi] = now_ns;
  ++counters_.messages_out;
  return std::move(s).value();
}

std::vector<std::string> Outbound::static_sentences(const ais::StaticVoyageData& d) {
  const bool own = options_.own_mmsi && *options_.own_mmsi == d.mmsi;
  ais::Result<std::vector<std::string>> s =
      nmea::encode_static(d, encode_options(own, d.source_time_ns));
  sequential_id_ = (sequential_id_ + 1) % 10;
  if (!s) {
    ++counters_.invalid;
    last_error_ = s.error().message();
    return {};
  }
  ++counters_.messages_out;
  return std::move(s).value();
}

std::vector<std::string> Outbound::on_position(const ais::PositionReport& r, std::int64_t now_ns) {
  ++counters_.positions_in;
  if (echo_ && echo_->is_echo(r)) {
    ++counters_.echo_skipped;
    return {};
  }
  if (!options_.filter.passes(r.mmsi)) {
    ++counters_.filtered;
    return {};
  }
  const bool own = options_.own_mmsi && *options_.own_mmsi == r.mmsi;
  return position_sentences(r, own, now_ns);
}

std::vector<std::string> Outbound::on_own_ship(const ais::OwnShipState& s, std::int64_t now_ns) {
  if (!options_.own_mmsi || s.position.mmsi != *options_.own_mmsi) return {};
  ++counters_.own_states_in;
  if (!options_.filter.passes(s.position.mmsi)) {
    ++counters_.filtered;
    return {};
  }
  return position_sentences(s.position, true, now_ns);
}

std::vector<std::string> Outbound::on_static(const ais::StaticVoyageData& d, std::int64_t now_ns) {
  ++counters_.statics_in;
  if (echo_ && echo_->is_echo(d)) {
    ++counters_.echo_skipped;
    return {};
  }
  if (!options_.filter.passes(d.mmsi)) {
    ++counters_.filtered;
    return {};
  }
  if (const ais::Validation v = ais::validate(d); !v) {
    ++counters_.invalid;
    last_error_ = v.error().message();
    return {};
  }
  auto [it, inserted] = statics_.try_emplace(d.mmsi);
  const bool changed = inserted || !same_content(it->second.data, d);
  it->second.data = d;
  if (!changed) return {};
  it->second.sent_ns = now_ns;
  return static_sentences(d);
}

std::vector<std::string> Outbound::due(std::int64_t now_ns) {
  std::vector<std::string> out;
  if (options_.static_interval_ns <= 0) return out;
  for (auto& [mmsi, s] : statics_) {
    if (now_ns - s.sent_ns < options_.static_interval_ns) continue;
    s.sent_ns = now_ns;
    std::vector<std::string> part = static_sentences(s.data);
    out.insert(out.end(), std::make_move_iterator(part.begin()),
               std::make_move_iterator(part.end()));
  }
  return out;
}

}  // namespace alongside::gateway
