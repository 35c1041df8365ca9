#pragma once
// Random AIS reports and static data within every field's range (n/a with some probability),
// for the codec's property tests, the gpsd agreement test and the benchmark. Fixed seeds.

#include <cstdint>
#include <random>
#include <string>

#include "common/ais/messages.h"

namespace alongside::nmea::testing {

struct Random {
  explicit Random(std::uint64_t seed = 20261217) : rng(seed) {}
  std::mt19937_64 rng;
  double uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<>(lo, hi)(rng); }
  bool chance(double p) { return uniform(0, 1) < p; }
  std::string text(std::size_t max) {
    // Six-bit set without '@' (a '@' ends the text on decoding): ' '..'?' and 'A'..'_'.
    std::string s(static_cast<std::size_t>(integer(0, static_cast<int>(max))), ' ');
    for (char& c : s) {
      const int v = integer(1, 63);
      c = static_cast<char>(v < 32 ? v + 64 : v);
    }
    return s;
  }
};

inline ais::PositionReport random_report(Random& g, ais::AisClass cls) {
  ais::PositionReport r;
  r.mmsi = static_cast<std::uint32_t>(g.integer(100000000, 999999999));
  r.ais_class = cls;
  r.navigation_status = static_cast<std::uint8_t>(g.integer(0, 15));
  r.rate_of_turn_deg_per_min = g.chance(0.1)
                                   ? ais::kRotNotAvailableDegPerMin
                                   : g.uniform(-ais::kRotMaxDegPerMin, ais::kRotMaxDegPerMin);
  r.sog_kn = g.chance(0.1) ? ais::kSogNotAvailableKn : g.uniform(0, 102.2);
  r.position_accuracy_high = g.chance(0.5);
  r.longitude_deg = g.chance(0.1) ? ais::kLongitudeNotAvailableDeg : g.uniform(-180, 180);
  r.latitude_deg = g.chance(0.1) ? ais::kLatitudeNotAvailableDeg : g.uniform(-90, 90);
  r.cog_deg = g.chance(0.1) ? ais::kCogNotAvailableDeg : g.uniform(0, 359.999);
  r.true_heading_deg = g.chance(0.1) ? ais::kHeadingNotAvailableDeg : g.uniform(0, 359.999);
  r.utc_second = static_cast<std::uint8_t>(g.integer(0, 63));
  r.manoeuvre_indicator = static_cast<std::uint8_t>(g.integer(0, 2));
  r.raim = g.chance(0.5);
  return r;
}

inline ais::StaticVoyageData random_static(Random& g, ais::AisClass cls) {
  ais::StaticVoyageData s;
  s.mmsi = static_cast<std::uint32_t>(g.integer(100000000, 979999999));
  s.ais_class = cls;
  s.imo = g.chance(0.2) ? 0U : static_cast<std::uint32_t>(g.integer(1000000, 9999999));
  s.call_sign = g.text(7);
  s.name = g.text(20);
  s.ship_type = static_cast<std::uint8_t>(g.integer(0, 255));
  s.to_bow_m = static_cast<std::uint16_t>(g.integer(0, 511));
  s.to_stern_m = static_cast<std::uint16_t>(g.integer(0, 511));
  s.to_port_m = static_cast<std::uint8_t>(g.integer(0, 63));
  s.to_starboard_m = static_cast<std::uint8_t>(g.integer(0, 63));
  s.epfd_type = static_cast<std::uint8_t>(g.integer(0, 15));
  s.eta_month = static_cast<std::uint8_t>(g.integer(0, 12));
  s.eta_day = static_cast<std::uint8_t>(g.integer(0, 31));
  s.eta_hour = static_cast<std::uint8_t>(g.integer(0, 24));
  s.eta_minute = static_cast<std::uint8_t>(g.integer(0, 60));
  s.draught_m = g.uniform(0, 25.5);
  s.destination = g.text(20);
  return s;
}

}  // namespace alongside::nmea::testing
