#include "common/dds/scaled_clock.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace alongside::dds {

namespace {

using std::chrono::nanoseconds;
using std::chrono::system_clock;

double validated(double time_scale) {
  if (!std::isfinite(time_scale) || time_scale <= 0.0 || time_scale > ScaledClock::kMaxTimeScale) {
    std::ostringstream msg;
    msg << "time scale must be finite and in (0, " << ScaledClock::kMaxTimeScale << "], got "
        << time_scale;
    throw std::invalid_argument(msg.str());
  }
  return time_scale;
}

}  // namespace

ScaledClock::ScaledClock(double time_scale, system_clock::time_point epoch)
    : time_scale_(validated(time_scale)), epoch_(epoch) {}

system_clock::time_point ScaledClock::wall_now() const {
  return system_anchor_ + std::chrono::duration_cast<system_clock::duration>(
                              std::chrono::steady_clock::now() - steady_anchor_);
}

std::chrono::steady_clock::time_point ScaledClock::steady_of(system_clock::time_point t) const {
  return steady_anchor_ +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(t - system_anchor_);
}

std::int64_t ScaledClock::now_ns() const {
  const auto wall_ns = std::chrono::duration_cast<nanoseconds>(wall_now() - epoch_);
  // long double keeps all 64 bits of a ns count, so scale 1 is exact.
  return static_cast<std::int64_t>(
      std::floor(static_cast<long double>(wall_ns.count()) * time_scale_));
}

std::int64_t ScaledClock::now_unix_ns() const {
  return std::chrono::duration_cast<nanoseconds>(epoch_.time_since_epoch()).count() + now_ns();
}

system_clock::time_point ScaledClock::wall_time_of(std::int64_t scenario_ns) const {
  const long double wall_ns = std::ceil(static_cast<long double>(scenario_ns) / time_scale_);
  return epoch_ + std::chrono::duration_cast<system_clock::duration>(
                      nanoseconds(static_cast<std::int64_t>(wall_ns)));
}

bool ScaledClock::sleep_until_scenario(std::int64_t scenario_ns) {
  auto target = steady_of(wall_time_of(scenario_ns));
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopped_) {
    if (now_ns() >= scenario_ns) return true;
    if (wake_.wait_until(lock, target) == std::cv_status::timeout && now_ns() < scenario_ns) {
      // Rounding left the target a hair early: step past it rather than spin.
      target += std::chrono::microseconds(1);
    }
  }
  return false;
}

bool ScaledClock::sleep_until_scenario_precise(std::int64_t scenario_ns,
                                               std::chrono::nanoseconds spin) {
  const auto spin_scenario_ns =
      static_cast<std::int64_t>(std::llround(static_cast<double>(spin.count()) * time_scale_));
  if (!sleep_until_scenario(scenario_ns - spin_scenario_ns)) return false;
  while (now_ns() < scenario_ns) {
    if (stopped()) return false;
    std::this_thread::yield();
  }
  return !stopped();
}

void ScaledClock::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
  }
  wake_.notify_all();
}

bool ScaledClock::stopped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopped_;
}

}  // namespace alongside::dds
