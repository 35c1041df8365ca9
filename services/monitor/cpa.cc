#include "services/monitor/cpa.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace alongside::monitor {

Cpa closest_point_of_approach(const Eigen::Vector2d& p_a_n_m, const Eigen::Vector2d& v_a_n_mps,
                              const Eigen::Vector2d& p_b_n_m, const Eigen::Vector2d& v_b_n_mps) {
  const Eigen::Vector2d r = p_b_n_m - p_a_n_m;
  const Eigen::Vector2d w = v_b_n_mps - v_a_n_mps;
  const double w2 = w.squaredNorm();
  if (w2 < kMinRelativeSpeedSq) return {r.norm(), 0.0};
  const double tcpa_s = -r.dot(w) / w2;
  return {(r + w * tcpa_s).norm(), tcpa_s};
}

namespace {

bool usable(const CpaTrack& t) { return t.p_n_m.allFinite() && t.v_n_mps.allFinite(); }

bool excluded(const CpaSearch& search, std::uint32_t a, std::uint32_t b) {
  if (!search.excluded) return false;
  const auto [x, y] = *search.excluded;
  return (a == x && b == y) || (a == y && b == x);
}

/// Tests one pair; appends it to `out` if dangerous.
void test_pair(const CpaTrack& a, const CpaTrack& b, const CpaSearch& search,
               std::vector<CpaPair>& out) {
  if (excluded(search, a.mmsi, b.mmsi)) return;
  const Cpa c = closest_point_of_approach(a.p_n_m, a.v_n_mps, b.p_n_m, b.v_n_mps);
  if (!is_dangerous(c, search.cpa_min_m, search.tcpa_max_s)) return;
  CpaPair p;
  p.mmsi_a = std::min(a.mmsi, b.mmsi);
  p.mmsi_b = std::max(a.mmsi, b.mmsi);
  p.cpa = c;
  p.range_m = (b.p_n_m - a.p_n_m).norm();
  out.push_back(p);
}

void sort_pairs(std::vector<CpaPair>& pairs) {
  std::sort(pairs.begin(), pairs.end(), [](const CpaPair& x, const CpaPair& y) {
    if (x.cpa.cpa_m != y.cpa.cpa_m) return x.cpa.cpa_m < y.cpa.cpa_m;
    if (x.mmsi_a != y.mmsi_a) return x.mmsi_a < y.mmsi_a;
    return x.mmsi_b < y.mmsi_b;
  });
}

}  // namespace

std::vector<CpaPair> dangerous_pairs_brute_force(const std::vector<CpaTrack>& tracks,
                                                 const CpaSearch& search) {
  std::vector<CpaPair> out;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    if (!usable(tracks[i])) continue;
    for (std::size_t j = i + 1; j < tracks.size(); ++j) {
      if (usable(tracks[j])) test_pair(tracks[i], tracks[j], search, out);
    }
  }
  sort_pairs(out);
  return out;
}

std::vector<CpaPair> dangerous_pairs(const std::vector<CpaTrack>& tracks, const CpaSearch& search,
                                     CpaSearchStats* stats) {
  std::vector<CpaPair> out;
  CpaSearchStats local;
  // Usable tracks and their reach radii rho_i = |v_i| T + d_min / 2.
  std::vector<std::uint32_t> index;
  std::vector<double> reach;
  index.reserve(tracks.size());
  reach.reserve(tracks.size());
  double n_lo = std::numeric_limits<double>::infinity(), e_lo = n_lo;
  double n_hi = -n_lo, e_hi = -n_lo;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const CpaTrack& t = tracks[i];
    if (!usable(t)) continue;
    const double rho = t.v_n_mps.norm() * search.tcpa_max_s + 0.5 * search.cpa_min_m;
    index.push_back(static_cast<std::uint32_t>(i));
    reach.push_back(rho);
    n_lo = std::min(n_lo, t.p_n_m.x() - rho);
    n_hi = std::max(n_hi, t.p_n_m.x() + rho);
    e_lo = std::min(e_lo, t.p_n_m.y() - rho);
    e_hi = std::max(e_hi, t.p_n_m.y() + rho);
  }
  const std::size_t n = index.size();
  local.tracks = n;
  if (n < 2) {
    if (stats) *stats = local;
    return out;
  }
  // Cell size: the 90th percentile of the box widths 2 rho, >= 1 m, coarsened to <= 4 N cells.
  std::vector<double> widths(reach);
  const std::size_t k = std::min(n - 1, n * 9 / 10);
  std::nth_element(widths.begin(), widths.begin() + static_cast<std::ptrdiff_t>(k), widths.end());
  double cell_m = std::max(1.0, 2.0 * widths[k]);
  const double span_n = n_hi - n_lo, span_e = e_hi - e_lo;
  const double max_cells = 4.0 * static_cast<double>(n);
  while ((std::floor(span_n / cell_m) + 1.0) * (std::floor(span_e / cell_m) + 1.0) > max_cells) {
    cell_m *= 1.5;
  }
  const auto cell_of = [cell_m](double x, double lo) {
    return static_cast<std::int64_t>(std::floor((x - lo) / cell_m));
  };
  const std::int64_t cells_e = cell_of(e_hi, e_lo) + 1;
  const auto key_of = [cells_e](std::int64_t in, std::int64_t ie) { return in * cells_e + ie; };

  // (cell, track) entries sorted by cell, then copied in that order into one contiguous array
  // (the pair loop reads neighbours in memory, not tracks scattered over the input).
  std::vector<std::pair<std::int64_t, std::uint32_t>> entries;
  entries.reserve(4 * n);
  for (std::size_t u = 0; u < n; ++u) {
    const CpaTrack& t = tracks[index[u]];
    const double rho = reach[u];
    const std::int64_t in0 = cell_of(t.p_n_m.x() - rho, n_lo),
                       in1 = cell_of(t.p_n_m.x() + rho, n_lo);
    const std::int64_t ie0 = cell_of(t.p_n_m.y() - rho, e_lo),
                       ie1 = cell_of(t.p_n_m.y() + rho, e_lo);
    for (std::int64_t in = in0; in <= in1; ++in) {
      for (std::int64_t ie = ie0; ie <= ie1; ++ie) {
        entries.emplace_back(key_of(in, ie), static_cast<std::uint32_t>(u));
      }
    }
  }
  std::sort(entries.begin(), entries.end());
  struct Entry {
    double n_m, e_m, rho_m;
    std::uint32_t track;
  };
  std::vector<Entry> packed;
  packed.reserve(entries.size());
  for (const auto& [key, u] : entries) {
    const CpaTrack& t = tracks[index[u]];
    packed.push_back({t.p_n_m.x(), t.p_n_m.y(), reach[u], index[u]});
  }
  for (std::size_t begin = 0; begin < entries.size();) {
    std::size_t end = begin + 1;
    while (end < entries.size() && entries[end].first == entries[begin].first) ++end;
    ++local.cells;
    const std::int64_t key = entries[begin].first;
    for (std::size_t x = begin; x < end; ++x) {
      const Entry& a = packed[x];
      for (std::size_t y = x + 1; y < end; ++y) {
        const Entry& b = packed[y];
        const double reach_m = a.rho_m + b.rho_m;
        if (std::abs(a.n_m - b.n_m) > reach_m || std::abs(a.e_m - b.e_m) > reach_m) continue;
        // Each pair once: in the cell of the lower corner of the boxes' intersection.
        const double lo_n = std::max(a.n_m - a.rho_m, b.n_m - b.rho_m);
        const double lo_e = std::max(a.e_m - a.rho_m, b.e_m - b.rho_m);
        if (key_of(cell_of(lo_n, n_lo), cell_of(lo_e, e_lo)) != key) continue;
        ++local.pair_tests;
        test_pair(tracks[a.track], tracks[b.track], search, out);
      }
    }
    begin = end;
  }
  sort_pairs(out);
  if (stats) *stats = local;
  return out;
}

}  // namespace alongside::monitor
