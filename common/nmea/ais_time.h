#pragma once
// The time of an AIS position report's fix from its UTC second (issue 7, item 3;
// docs/ais_rate.md, "Time stamps"). A class A / B position report carries only the UTC second
// (0-59) of the GNSS fix its position comes from (ITU-R M.1371-5 Annex 2, messages 1-3 and
// 18-19, "Time stamp": 60 not available, 61 manual input, 62 dead reckoning, 63 positioning
// system inoperative). A receiver that stamps the arrival time t_a recovers the fix time as
// the latest whole UTC second t <= t_a whose second of the minute is utc_second:
//
//   s_a = floor(t_a / 1 s)                       (t_a's whole second, since the epoch)
//   d   = (s_a mod 60 - utc_second) mod 60       (whole seconds back, 0-59; mod >= 0)
//   t   = (s_a - d) x 1 s
//
// Unambiguous while the latency t_a - t stays under 60 s (a report 60 s or more old is taken
// for a younger one of the same second; max_age_s rejects implausible ages). The fix is
// assumed on the whole second (a 1 Hz GNSS receiver fixes on the UTC second); the position
// is then up to ~1 s old when the report goes out. Times are ns since the Unix epoch (UTC, no
// leap seconds: the epoch's own POSIX seconds). Pure; never throws.

#include <cstdint>
#include <optional>

namespace alongside::nmea {

/// The fix time of a report that arrived at arrival_ns and says utc_second, ns since the
/// epoch: the latest whole second <= arrival_ns whose second of the minute is utc_second.
/// @param max_age_s the largest plausible arrival_ns - fix time, whole seconds (0-59; 59:
///        any age the second can express).
/// @return nullopt for utc_second 60-63 (no time stamp), for an age d > max_age_s (a wrong
///         clock or a wrapped minute: the caller keeps the arrival), for max_age_s outside
///         0-59, and within 61 s of the int64 range's lower end (no representable answer).
std::optional<std::int64_t> ais_fix_time_ns(std::int64_t arrival_ns, std::uint8_t utc_second,
                                            int max_age_s = 59);

}  // namespace alongside::nmea
