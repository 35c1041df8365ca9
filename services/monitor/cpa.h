#pragma once
// Closest point of approach (CPA) between straight-line tracks in the local NED plane, and the
// search for every pair of a fleet that comes too close, with a spatial prefilter. Eigen only.
//
// Two vessels a and b at p_a, p_b (m, NED [N, E]) moving at constant v_a, v_b (m/s, NED):
//   r = p_b - p_a,  w = v_b - v_a           (relative position and velocity of b seen from a)
//   TCPA = -(r . w) / |w|^2                 (s from now; negative: the CPA is behind them)
//   CPA  = |r + w TCPA|                     (m, centre to centre)
// With |w|^2 < kMinRelativeSpeedSq (no relative motion) the distance never changes: TCPA = 0,
// CPA = |r|.
//
// A pair is dangerous when CPA < cpa_min_m and 0 <= TCPA <= tcpa_max_s (ARPA's rule: a pair
// that has passed its CPA, TCPA < 0, no longer is, even if it is still close).
//
// Prefilter (dangerous_pairs): a pair can only be dangerous if its distance now is under
// cpa_min_m + |w| tcpa_max_s <= cpa_min_m + (|v_a| + |v_b|) tcpa_max_s, so each track gets a
// reach radius rho_i = |v_i| tcpa_max_s + cpa_min_m / 2, and only pairs whose reach boxes
// overlap are tested. The boxes go into a uniform grid (cell = the 90th percentile of 2 rho_i,
// at least 1 m, coarsened so that there are at most 4 N cells): a track sits in every cell its
// box touches, all pairs in a cell are tested, and a pair is tested only in the cell holding
// the lower corner of the two boxes' intersection (each pair once). Cost: O(N log N) for the
// sort of the (track, cell) entries, plus the entry pairs that share a cell (a cheap box test),
// plus a CPA for each pair whose boxes overlap, about N^2 rho^2 / A of them for N tracks over
// an area A. Measured (tests/bench/monitor_core_bench.cc): 1,000 ships at up to 12 m/s over
// 20 km x 20 km, 100 m within 60 s: 2,925 CPAs instead of 499,500, 0.3 ms; 10,000 over the same
// area: 23 ms. With a reach as large as the area (0.5 nm within 12 min) it is no better than
// the brute force.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace alongside::monitor {

/// Below this squared relative speed (m^2/s^2) two tracks count as not moving relative to
/// each other (1 mm/s).
inline constexpr double kMinRelativeSpeedSq = 1e-6;

struct Cpa {
  double cpa_m = 0.0;   ///< distance at the closest point of approach, m, >= 0
  double tcpa_s = 0.0;  ///< time to it from now, s (negative: already passed)
  bool operator==(const Cpa&) const = default;
};

/// CPA and TCPA of b relative to a (the formulas above). All NED, m and m/s.
Cpa closest_point_of_approach(const Eigen::Vector2d& p_a_n_m, const Eigen::Vector2d& v_a_n_mps,
                              const Eigen::Vector2d& p_b_n_m, const Eigen::Vector2d& v_b_n_mps);

/// The rule above: cpa_m < cpa_min_m and 0 <= tcpa_s <= tcpa_max_s.
constexpr bool is_dangerous(const Cpa& c, double cpa_min_m, double tcpa_max_s) {
  return c.cpa_m < cpa_min_m && c.tcpa_s >= 0.0 && c.tcpa_s <= tcpa_max_s;
}

/// One vessel for the pair search: its position now and its velocity over ground.
struct CpaTrack {
  std::uint32_t mmsi = 0;
  Eigen::Vector2d p_n_m = Eigen::Vector2d::Zero();    ///< NED [N, E], m
  Eigen::Vector2d v_n_mps = Eigen::Vector2d::Zero();  ///< NED [v_N, v_E], m/s
};

/// A dangerous pair, mmsi_a < mmsi_b.
struct CpaPair {
  std::uint32_t mmsi_a = 0, mmsi_b = 0;
  Cpa cpa;
  double range_m = 0.0;  ///< distance now
  bool operator==(const CpaPair&) const = default;
};

struct CpaSearchStats {
  std::size_t tracks = 0;
  std::size_t pair_tests = 0;  ///< pairs whose CPA was computed (after the prefilter)
  std::size_t cells = 0;       ///< grid cells used
};

struct CpaSearch {
  double cpa_min_m = 0.0;    ///< > 0
  double tcpa_max_s = 60.0;  ///< >= 0
  /// An unordered pair of MMSIs never reported (the formation pair), if any.
  std::optional<std::pair<std::uint32_t, std::uint32_t>> excluded;
};

/// Every dangerous pair among `tracks` (MMSIs distinct), closest CPA first (ties: by MMSIs).
/// Tracks with a non-finite position or velocity are skipped. @param stats if not null, what
/// the search cost.
std::vector<CpaPair> dangerous_pairs(const std::vector<CpaTrack>& tracks, const CpaSearch& search,
                                     CpaSearchStats* stats = nullptr);

/// The same by testing all N (N - 1) / 2 pairs: the reference for the tests and the bench.
std::vector<CpaPair> dangerous_pairs_brute_force(const std::vector<CpaTrack>& tracks,
                                                 const CpaSearch& search);

}  // namespace alongside::monitor
