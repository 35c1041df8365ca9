#pragma once
// Reading alongside-monitor's JSON Lines status stream (docs/monitor.md) in a test: the stream
// read incrementally while the fleet runs, and accessors for the fields the fleet tests judge
// by (mode, time, formation error, vessel stale flag, per-topic counts).

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace alongside::testing {

/// The monitor's stream, read incrementally: complete lines only; a line that does not parse
/// (a NaN would make one) is counted.
class Stream {
 public:
  using json = nlohmann::json;

  explicit Stream(std::filesystem::path path) : path_(std::move(path)) {}
  void poll() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t last_nl = chunk.rfind('\n');
    if (last_nl == std::string::npos) return;
    offset_ += last_nl + 1;
    std::istringstream lines(chunk.substr(0, last_nl + 1));
    std::string line;
    while (std::getline(lines, line)) {
      if (line.empty()) continue;
      json j = json::parse(line, nullptr, /*allow_exceptions=*/false);
      if (j.is_discarded()) {
        ++unparsable_;
        continue;
      }
      if (j.value("type", "") == "final") {
        final_ = j;
      } else {
        lines_.push_back(std::move(j));
      }
    }
  }
  /// The first status line (from index `from` on) satisfying pred, polling until the deadline.
  std::optional<json> wait_for(const std::function<bool(const json&)>& pred,
                               std::chrono::milliseconds deadline, std::size_t from = 0) {
    const auto end = std::chrono::steady_clock::now() + deadline;
    std::size_t i = from;
    while (true) {
      poll();
      for (; i < lines_.size(); ++i) {
        if (pred(lines_[i])) return lines_[i];
      }
      if (std::chrono::steady_clock::now() > end) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  std::optional<json> wait_for_t(double t_s, std::chrono::milliseconds deadline) {
    return wait_for([t_s](const json& j) { return j.value("t_s", 0.0) >= t_s; }, deadline);
  }
  const std::vector<json>& lines() const { return lines_; }
  const std::optional<json>& final_line() const { return final_; }
  int unparsable() const { return unparsable_; }

 private:
  std::filesystem::path path_;
  std::uintmax_t offset_ = 0;
  std::vector<json> lines_;
  std::optional<json> final_;
  int unparsable_ = 0;
};

/// The follower's mode in a status line ("" before any CoordinationStatus).
inline std::string mode_of(const nlohmann::json& j) {
  return j["follower"].is_object() ? j["follower"].value("mode", "") : "";
}
/// The monitor's scenario time of a line.
inline double t_of(const nlohmann::json& j) { return j.value("t_s", 0.0); }
/// The monitor's own position error at the newest own-ship state, if it has one.
inline std::optional<double> error_of(const nlohmann::json& j) {
  if (!j["formation"].is_object() || !j["formation"]["position_error_m"].is_number()) {
    return std::nullopt;
  }
  return j["formation"]["position_error_m"].get<double>();
}
/// The vessel's stale-command flag (navigation status 2).
inline bool stale_of(const nlohmann::json& j) {
  return j["vessel"].is_object() && j["vessel"].value("stale", false);
}
/// A per-topic count: topic_count(j, "position_report", "lost").
inline std::uint64_t topic_count(const nlohmann::json& j, const char* topic, const char* key) {
  return j["topics"][topic][key].get<std::uint64_t>();
}

/// Max formation error over status lines with t in [t0, t1].
inline double max_error(const std::vector<nlohmann::json>& lines, double t0, double t1) {
  double m = 0.0;
  for (const nlohmann::json& j : lines) {
    if (t_of(j) < t0 || t_of(j) > t1) continue;
    if (auto e = error_of(j)) m = std::max(m, *e);
  }
  return m;
}

/// Max |force_x|, |force_y| (N) of the newest thrust command in status lines with t in [t0, t1]
/// (the monitor samples it at its status period: a lower bound of the true peak).
inline double max_force(const std::vector<nlohmann::json>& lines, double t0, double t1) {
  double m = 0.0;
  for (const nlohmann::json& j : lines) {
    if (t_of(j) < t0 || t_of(j) > t1 || !j["commands"]["last"].is_object()) continue;
    const nlohmann::json& c = j["commands"]["last"];
    m = std::max(
        {m, std::abs(c["force_x_n"].get<double>()), std::abs(c["force_y_n"].get<double>())});
  }
  return m;
}

/// Largest change of force_x or force_y (N) between consecutive status lines with t in
/// [t0, t1]: a thrust step, as opposed to a thrust the formation error calls for.
inline double max_force_step(const std::vector<nlohmann::json>& lines, double t0, double t1) {
  double m = 0.0;
  std::optional<std::pair<double, double>> prev;
  for (const nlohmann::json& j : lines) {
    if (t_of(j) < t0 || t_of(j) > t1 || !j["commands"]["last"].is_object()) continue;
    const nlohmann::json& c = j["commands"]["last"];
    const std::pair<double, double> f{c["force_x_n"].get<double>(), c["force_y_n"].get<double>()};
    if (prev) {
      m = std::max({m, std::abs(f.first - prev->first), std::abs(f.second - prev->second)});
    }
    prev = f;
  }
  return m;
}

}  // namespace alongside::testing
