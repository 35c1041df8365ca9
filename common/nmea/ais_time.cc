#include "common/nmea/ais_time.h"

#include <limits>

namespace alongside::nmea {
namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

// Floor division and a modulo in [0, b) for b > 0 (C++'s / and % truncate towards zero).
std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}
std::int64_t floor_mod(std::int64_t a, std::int64_t b) {
  const std::int64_t r = a % b;
  return r < 0 ? r + b : r;
}

}  // namespace

std::optional<std::int64_t> ais_fix_time_ns(std::int64_t arrival_ns, std::uint8_t utc_second,
                                            int max_age_s) {
  if (utc_second > 59 || max_age_s < 0 || max_age_s > 59) return std::nullopt;
  // (s_a - 60) x 1 s must be representable.
  if (arrival_ns < std::numeric_limits<std::int64_t>::min() + 61 * kNsPerSecond) {
    return std::nullopt;
  }
  const std::int64_t s_a = floor_div(arrival_ns, kNsPerSecond);
  const std::int64_t d = floor_mod(floor_mod(s_a, 60) - utc_second, 60);
  if (d > max_age_s) return std::nullopt;
  return (s_a - d) * kNsPerSecond;
}

}  // namespace alongside::nmea
