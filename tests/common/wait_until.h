#pragma once
// Waiting on a condition with a deadline (no sleep-and-hope): the process tests' one poll loop.

#include <chrono>
#include <functional>
#include <thread>

namespace alongside::testing {

/// Waits until pred holds or the deadline passes (polling every 20 ms). @return pred held.
inline bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace alongside::testing
