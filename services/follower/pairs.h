#pragma once
// alongside-follower --pairs FILE (issue 10): the coordination pairs one follower runs
// (services/follower/pairs.proto says the file's format and docs/scale.md the design), and the
// checks between pairs that follow the same leader: a minimum separation between their
// stations at start and for every setpoint, and between their vessels' measured positions at
// every control step. DDS-free, no logging (style.md "Math apart from middleware").
//
// Station positions are in the leader's body frame (x forward, y starboard), from the reference
// vehicle (thesis Sec. 2.2.5, App. B; coordination.md sec. 2: x_r = x_m + R(psi_m) d_r with
// d_r = [d cos g, d sin g, 0]):
// the distance between two stations of one leader is |d1 [cos g1, sin g1] - d2 [cos g2, sin g2]|
// whatever the leader's pose.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/control/reference_vehicle.h"

namespace alongside::follower {

/// pairs.proto LeaderSource.
enum class LeaderSource : std::uint8_t {
  kReport,  ///< the leader's PositionReport
  kVessel,  ///< another vessel's OwnShipState (a convoy)
};
std::string_view leader_source_name(LeaderSource s);  ///< "report", "vessel"

/// PairsFile.min_separation_m when unset, m.
inline constexpr double kDefaultPairSeparationM = 5.0;

/// One pair of the file (pairs.proto Pair), checked.
struct PairSpec {
  std::string name;
  std::uint32_t leader_mmsi = 0;
  std::uint32_t vessel_mmsi = 0;
  LeaderSource leader_source = LeaderSource::kReport;
  std::string config;             ///< empty: the follower's --config
  std::vector<std::string> sets;  ///< after the follower's --set
  int line = 0;                   ///< where the pair starts in the file (1-based; 0: unknown)
};

struct PairsSpec {
  std::vector<PairSpec> pairs;
  double min_separation_m = kDefaultPairSeparationM;
};

/// Parses and checks a pairs file: the text format (an unknown field or a typo names its line
/// and column), at least one pair, every name unique and [A-Za-z0-9_.-]{1,32}, MMSIs of 9
/// digits, leader and vessel different, at most one pair per vessel, min_separation_m > 0 and
/// finite, and no cycle of pairs each leading the next by its vessel (A's vessel leads B, B's
/// leads A). @throws std::invalid_argument "FILE:LINE: pair 'NAME' FIELD: problem".
PairsSpec load_pairs(const std::string& path);
/// As load_pairs, on the file's text (`path` only names it in errors).
PairsSpec parse_pairs(const std::string& text, const std::string& path);

/// A station's position in its leader's body frame, m: d [cos g, sin g].
Eigen::Vector2d station_position_b(const control::ReferenceOffset& station);
/// Distance between two stations of one leader, m.
double station_distance_m(const control::ReferenceOffset& a, const control::ReferenceOffset& b);

/// Two pairs of one leader whose stations are closer than the minimum separation.
struct StationConflict {
  std::size_t a = 0, b = 0;  ///< indexes into the stations given, a < b
  double distance_m = 0.0;
};
/// The pairs of one leader whose stations (one per pair; the kept station of a pair that starts
/// broken away) are closer than min_separation_m; `leaders[i]` groups them.
std::vector<StationConflict> station_conflicts(
    const std::vector<std::uint32_t>& leaders,
    const std::vector<control::ReferenceOffset>& stations, double min_separation_m);

/// A vessel's newest measured position, for the separation check between pairs.
struct VesselFix {
  std::uint32_t leader_mmsi = 0;  ///< the pair's leader: only pairs of one leader are compared
  std::uint32_t vessel_mmsi = 0;
  std::optional<Eigen::Vector2d> position_n;  ///< [N m, E m] in the fleet frame; none: no fix
  std::int64_t source_time_ns = 0;
};
/// The nearest vessel of another pair with the same leader.
struct Nearest {
  std::uint32_t vessel_mmsi = 0;  ///< 0: none
  double distance_m = 0.0;
};
/// For every fix, the nearest fix of another pair with the same leader, among fixes with a
/// position no older than max_age_ns at now_unix_ns (a stale fix is nobody's neighbour: its
/// vessel may be anywhere now). O(sum of group sizes squared): groups are a few ships.
std::vector<Nearest> nearest_of_same_leader(const std::vector<VesselFix>& fixes,
                                            std::int64_t now_unix_ns, std::int64_t max_age_ns);

/// A station guard for StationControl::set_station_guard: refuses a station closer than
/// min_separation_m to any of `others` (the stations in force and kept of the other pairs of
/// the leader, read when the guard runs), naming the pair and the distances.
/// @param others called at each check; gives (pair name, station) pairs.
struct NamedStation {
  std::string pair;
  control::ReferenceOffset station;
};
std::optional<std::string> check_station_against(const control::ReferenceOffset& candidate,
                                                 const std::vector<NamedStation>& others,
                                                 double min_separation_m);

}  // namespace alongside::follower
