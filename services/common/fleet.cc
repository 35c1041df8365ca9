#include "services/common/fleet.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <stdexcept>

namespace alongside::service {
namespace {

std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free int");
extern "C" void on_signal(int /*sig*/) { g_signals.fetch_add(1); }

/// How often the watcher looks at the counter (bounds the shutdown latency; no busy loop).
constexpr std::chrono::milliseconds kWatchPeriod{20};

}  // namespace

CLI::Validator positive_up_to(double max, const std::string& name) {
  return CLI::Validator(
      [max](std::string& in) -> std::string {
        double v = 0.0;
        try {
          std::size_t used = 0;
          v = std::stod(in, &used);
          if (used != in.size()) return "not a number: " + in;
        } catch (const std::exception&) {
          return "not a number: " + in;
        }
        if (!std::isfinite(v) || !(v > 0.0) || v > max) {
          return "must be in (0, " + std::to_string(max) + "], got " + in;
        }
        return {};
      },
      "(0, " + std::to_string(max) + "]", name);
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ",") + s;
  return out.empty() ? "none" : out;
}

void start_logging(const std::string& name, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(name);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %n: %v");
  spdlog::set_level(spdlog::level::from_str(level));
}

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

int signal_count() { return g_signals.load(); }

std::jthread stop_clock_on_signal(dds::ScaledClock& clock) {
  return std::jthread([&clock](std::stop_token stop) {
    while (!stop.stop_requested()) {
      if (g_signals.load() > 0) {
        clock.stop();
        return;
      }
      std::this_thread::sleep_for(kWatchPeriod);
    }
  });
}

}  // namespace alongside::service
