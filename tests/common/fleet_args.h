#pragma once
// The command line every process of a test fleet shares: one scenario, DDS domain, profiles
// file, time scale and epoch (the fleet's scaled clock, services/common/fleet.h), followed by
// each process's own options. Used by the whole-fleet tests and the latency benchmark.

#include <chrono>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace alongside::testing {

/// The Unix time (ns) lead_s from now: the epoch a test fleet starts on, leaving the processes
/// time to start and discover each other before scenario time 0.
inline std::int64_t epoch_ahead_ns(double lead_s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
             .count() +
         static_cast<std::int64_t>(lead_s * 1e9);
}

class FleetArgs {
 public:
  /// @param duration_s the processes' --duration-s (scenario s; 0: until signalled).
  FleetArgs(std::string scenario, int domain, std::string profiles, double time_scale,
            std::int64_t epoch_unix_ns, double duration_s = 0.0)
      : epoch_unix_ns_(epoch_unix_ns), common_{"--config",        std::move(scenario),
                                               "--domain",        std::to_string(domain),
                                               "--profiles",      std::move(profiles),
                                               "--time-scale",    std::to_string(time_scale),
                                               "--epoch-unix-ns", std::to_string(epoch_unix_ns),
                                               "--duration-s",    std::to_string(duration_s)} {}

  /// argv: the binary, the shared options, then `extra`.
  std::vector<std::string> operator()(const std::string& binary,
                                      const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> a{binary};
    a.insert(a.end(), common_.begin(), common_.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  std::int64_t epoch_unix_ns() const { return epoch_unix_ns_; }

 private:
  std::int64_t epoch_unix_ns_;
  std::vector<std::string> common_;
};

}  // namespace alongside::testing
