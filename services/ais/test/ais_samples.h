#pragma once
// Sample AIS data shared by the gateway's unit and process tests.

#include <cstdint>

#include "common/ais/messages.h"

namespace alongside::testing {

/// Class B static data of a small craft (24 A + 24 B): every field the two parts carry set.
inline ais::StaticVoyageData static_b(std::uint32_t mmsi) {
  ais::StaticVoyageData d;
  d.mmsi = mmsi;
  d.ais_class = ais::AisClass::kB;
  d.name = "BRAVO";
  d.call_sign = "LB1234";
  d.ship_type = 37;
  d.to_bow_m = 8;
  d.to_stern_m = 4;
  d.to_port_m = 2;
  d.to_starboard_m = 2;
  return d;
}

}  // namespace alongside::testing
