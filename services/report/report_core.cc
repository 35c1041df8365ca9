// alongside-report's analysis: the rules are in report_core.h's file comment.

#include "services/report/report_core.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <system_error>
#include <tuple>
#include <utility>

#include "common/ais/local_ned_frame.h"

namespace alongside::report {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::int64_t sample_time_ns(std::int64_t source_ns, std::int64_t log_ns) {
  return source_ns != 0 ? source_ns : log_ns;
}

template <typename T>
std::int64_t stamped_time_ns(const record::Stamped<T>& s) {
  return sample_time_ns(s.sample.source_time_ns, s.log_time_ns);
}
std::int64_t stamped_time_ns(const record::Stamped<ais::OwnShipState>& s) {
  return sample_time_ns(s.sample.position.source_time_ns, s.log_time_ns);
}

std::optional<std::int64_t> parse_int64(const std::string& s) {
  std::int64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<double> parse_double(const std::string& s) {
  double v = 0.0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

bool valid_position(double lat_deg, double lon_deg) {
  return std::isfinite(lat_deg) && std::isfinite(lon_deg) && lat_deg >= -90.0 && lat_deg <= 90.0 &&
         lon_deg >= -180.0 && lon_deg <= 180.0;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
    m = 0.5 * (m + lo);
  }
  return m;
}

std::size_t mode_index(ais::CoordinationMode m) {
  const auto i = static_cast<std::size_t>(m);
  return i < kModeCount ? i : 0;
}

std::string fmt_s(double v) {
  std::string s = std::to_string(v);
  while (s.size() > 1 && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

// One received leader report, in source-time order (see LinkStats).
struct LinkSample {
  double t_s = 0.0;
  std::uint64_t sequence = 0;
  bool duplicate = false;
  bool restart = false;
  std::uint64_t lost_before = 0;
  std::optional<double> latency_s;
};

// The reports of one MMSI (`reports`: pointers into the voyage, one pass groups them all).
std::vector<LinkSample> link_samples(
    const std::vector<const record::Stamped<ais::PositionReport>*>& reports, std::int64_t t0_ns) {
  std::vector<LinkSample> out;
  out.reserve(reports.size());
  for (const auto* rp : reports) {
    const auto& r = *rp;
    LinkSample s;
    s.t_s = static_cast<double>(stamped_time_ns(r) - t0_ns) * 1e-9;
    s.sequence = r.sample.sequence_number;
    if (r.sample.source_time_ns != 0) {
      s.latency_s = static_cast<double>(r.log_time_ns - r.sample.source_time_ns) * 1e-9;
    }
    out.push_back(s);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const LinkSample& a, const LinkSample& b) { return a.t_s < b.t_s; });
  // A duplicate is the same sample again (sequence and source time); a sequence number that
  // falls with a new source time is a restart of the sender.
  std::set<std::pair<std::uint64_t, double>> seen;
  std::optional<std::uint64_t> previous;
  for (LinkSample& s : out) {
    if (!seen.insert({s.sequence, s.t_s}).second) {
      s.duplicate = true;
      continue;
    }
    if (previous) {
      if (s.sequence > *previous) {
        s.lost_before = s.sequence - *previous - 1;
      } else {
        s.restart = true;
        seen.clear();
        seen.insert({s.sequence, s.t_s});
      }
    }
    previous = s.sequence;
  }
  return out;
}

std::optional<double> nominal_interval(const std::vector<LinkSample>& samples) {
  std::vector<double> dts;
  const LinkSample* prev = nullptr;
  for (const LinkSample& s : samples) {
    if (s.duplicate) continue;
    if (prev && !s.restart && s.sequence == prev->sequence + 1 && s.t_s > prev->t_s) {
      dts.push_back(s.t_s - prev->t_s);
    }
    prev = &s;
  }
  if (dts.empty()) return std::nullopt;
  return median(std::move(dts));
}

// LinkStats of the samples with t in [start, end). `edges`: count the pieces from start to the
// first and from the last to end as gaps.
LinkStats link_stats(const std::vector<LinkSample>& samples, double start_s, double end_s,
                     bool edges, std::optional<double> nominal_s, double gap_intervals) {
  LinkStats l;
  std::vector<double> times;
  double latency_sum = 0.0;
  std::size_t latency_n = 0;
  for (const LinkSample& s : samples) {
    if (!(s.t_s >= start_s && s.t_s < end_s)) continue;
    if (s.duplicate) {
      ++l.duplicates;
      continue;
    }
    ++l.received;
    l.lost += s.lost_before;
    if (s.restart) ++l.restarts;
    times.push_back(s.t_s);
    if (s.latency_s) {
      latency_sum += *s.latency_s;
      ++latency_n;
      l.max_latency_s = std::max(l.max_latency_s.value_or(-kInf), *s.latency_s);
    }
  }
  if (latency_n > 0) l.mean_latency_s = latency_sum / static_cast<double>(latency_n);
  std::vector<double> gaps;
  if (edges) {
    if (times.empty()) {
      gaps.push_back(end_s - start_s);
    } else {
      gaps.push_back(times.front() - start_s);
      gaps.push_back(end_s - times.back());
    }
  }
  for (std::size_t i = 1; i < times.size(); ++i) gaps.push_back(times[i] - times[i - 1]);
  for (const double g : gaps) {
    l.longest_gap_s = std::max(l.longest_gap_s, g);
    if (nominal_s && g > gap_intervals * *nominal_s) ++l.gaps_over;
  }
  return l;
}

// A run's samples, in time order.
struct RunData {
  std::uint32_t vessel = 0, follower = 0;
  std::vector<const ais::CoordinationStatus*> statuses;
  std::vector<double> t;  // per status
  std::vector<const ais::ThrustCommand*> commands;
  std::vector<double> command_t;
  double start_s = 0.0, end_s = 0.0;
};

FollowerCounters counters_of(const ais::CoordinationStatus& s) {
  FollowerCounters c;
  c.reports_received = s.reports_received;
  c.reports_rejected = s.reports_rejected;
  c.reports_lost = s.reports_lost;
  c.reports_deadline_missed = s.reports_deadline_missed;
  c.reports_dds_lost = s.reports_dds_lost;
  c.own_states_deadline_missed = s.own_states_deadline_missed;
  c.commands_deadline_missed = s.commands_deadline_missed;
  c.setpoints_applied = s.setpoints_applied;
  c.setpoints_refused = s.setpoints_refused;
  c.setpoints_rejected = s.setpoints_rejected;
  return c;
}

FollowerCounters minus(const FollowerCounters& a, const FollowerCounters& b) {
  const auto d = [](std::uint64_t x, std::uint64_t y) { return x > y ? x - y : 0; };
  FollowerCounters c;
  c.reports_received = d(a.reports_received, b.reports_received);
  c.reports_rejected = d(a.reports_rejected, b.reports_rejected);
  c.reports_lost = d(a.reports_lost, b.reports_lost);
  c.reports_deadline_missed = d(a.reports_deadline_missed, b.reports_deadline_missed);
  c.reports_dds_lost = d(a.reports_dds_lost, b.reports_dds_lost);
  c.own_states_deadline_missed = d(a.own_states_deadline_missed, b.own_states_deadline_missed);
  c.commands_deadline_missed = d(a.commands_deadline_missed, b.commands_deadline_missed);
  c.setpoints_applied = d(a.setpoints_applied, b.setpoints_applied);
  c.setpoints_refused = d(a.setpoints_refused, b.setpoints_refused);
  c.setpoints_rejected = d(a.setpoints_rejected, b.setpoints_rejected);
  return c;
}

WindowStats window_stats(const RunData& run, double start_s, double end_s,
                         const std::vector<LinkSample>& leader_link,
                         std::optional<double> nominal_s, const ReportOptions& o) {
  WindowStats w;
  w.start_s = start_s;
  w.end_s = end_s;
  w.covered_s = end_s - start_s;
  const std::size_t n = run.statuses.size();
  double sum_along = 0.0, sum_across = 0.0, sum_heading = 0.0, sum_pos = 0.0, sum_sat = 0.0;
  std::size_t sat_x = 0, sat_y = 0, sat_z = 0;
  std::optional<std::size_t> last_in, last_before;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = run.t[i];
    if (t < start_s) {
      last_before = i;
      continue;
    }
    if (t >= end_s) break;
    const ais::CoordinationStatus& s = *run.statuses[i];
    last_in = i;
    ErrorStats& e = w.errors;
    ++e.samples;
    const double along = std::abs(s.along_error_m), across = std::abs(s.across_error_m);
    const double heading = std::abs(s.heading_error_rad), pos = std::hypot(along, across);
    sum_along += along;
    sum_across += across;
    sum_heading += heading;
    sum_pos += pos;
    e.max_abs_along_m = std::max(e.max_abs_along_m, along);
    e.max_abs_across_m = std::max(e.max_abs_across_m, across);
    e.max_abs_heading_rad = std::max(e.max_abs_heading_rad, heading);
    e.max_position_m = std::max(e.max_position_m, pos);
    sum_sat += s.saturation_fraction;
    sat_x += s.saturated_x ? 1 : 0;
    sat_y += s.saturated_y ? 1 : 0;
    sat_z += s.saturated_z ? 1 : 0;
    const double next = i + 1 < n ? run.t[i + 1] : run.end_s;
    w.modes.duration_s[mode_index(s.mode)] += std::max(0.0, std::min(next, end_s) - t);
  }
  if (const std::size_t k = w.errors.samples; k > 0) {
    const double kd = static_cast<double>(k);
    w.errors.mean_abs_along_m = sum_along / kd;
    w.errors.mean_abs_across_m = sum_across / kd;
    w.errors.mean_abs_heading_rad = sum_heading / kd;
    w.errors.mean_position_m = sum_pos / kd;
    w.saturation.samples = k;
    w.saturation.mean_fraction = sum_sat / kd;
    w.saturation.share_x = static_cast<double>(sat_x) / kd;
    w.saturation.share_y = static_cast<double>(sat_y) / kd;
    w.saturation.share_z = static_cast<double>(sat_z) / kd;
  }
  if (last_in) {
    const FollowerCounters base =
        last_before ? counters_of(*run.statuses[*last_before]) : FollowerCounters{};
    w.counters = minus(counters_of(*run.statuses[*last_in]), base);
  }

  ThrustStats& th = w.thrust;
  for (std::size_t i = 0; i < run.commands.size(); ++i) {
    const double t = run.command_t[i];
    if (!(t >= start_s && t < end_s)) continue;
    const ais::ThrustCommand& c = *run.commands[i];
    ++th.commands;
    const double x = std::abs(c.force_x_n), y = std::abs(c.force_y_n), nz = std::abs(c.moment_z_nm);
    th.mean_abs_x_n += x;
    th.mean_abs_y_n += y;
    th.mean_abs_n_nm += nz;
    th.max_abs_x_n = std::max(th.max_abs_x_n, x);
    th.max_abs_y_n = std::max(th.max_abs_y_n, y);
    th.max_abs_n_nm = std::max(th.max_abs_n_nm, nz);
    double hold = std::min(static_cast<double>(c.valid_for_ns) * 1e-9, end_s - t);
    if (i + 1 < run.commands.size()) hold = std::min(hold, run.command_t[i + 1] - t);
    hold = std::max(hold, 0.0);
    th.impulse_x_ns += x * hold;
    th.impulse_y_ns += y * hold;
    th.impulse_n_nms += nz * hold;
  }
  if (th.commands > 0) {
    const double kd = static_cast<double>(th.commands);
    th.mean_abs_x_n /= kd;
    th.mean_abs_y_n /= kd;
    th.mean_abs_n_nm /= kd;
  }
  w.link = link_stats(leader_link, start_s, end_s, true, nominal_s, o.gap_intervals);
  return w;
}

// The phases of a run (rules 1-4 of report_core.h).
struct PhaseCut {
  PhaseKind kind;
  double start_s, end_s;
  std::optional<double> settling_time_s;
};

std::vector<PhaseCut> phase_cuts(const RunData& run, const std::vector<std::size_t>& cuts,
                                 const ReportOptions& o, std::optional<double>& first_settling_s,
                                 bool& first_seen) {
  std::vector<PhaseCut> out;
  const std::size_t n = run.statuses.size();
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    const std::size_t a = cuts[k], b = k + 1 < cuts.size() ? cuts[k + 1] : n;
    const double ta = run.t[a], tb = b < n ? run.t[b] : run.end_s;
    if (run.statuses[a]->broken_away) {
      out.push_back({PhaseKind::kBreakaway, ta, tb, std::nullopt});
      continue;
    }
    // next_out[i - a]: the first index >= i in [a, b) outside the band, or b.
    std::vector<std::size_t> next_out(b - a + 1, b);
    // Inside the band (a NaN error is outside).
    const auto inside = [&](std::size_t i) {
      const ais::CoordinationStatus& st = *run.statuses[i];
      const bool position = std::hypot(st.along_error_m, st.across_error_m) <= o.settle_band_m;
      const bool heading = o.settle_heading_band_rad <= 0.0 ||
                           std::abs(st.heading_error_rad) <= o.settle_heading_band_rad;
      return position && heading;
    };
    for (std::size_t i = b; i-- > a;) {
      next_out[i - a] = !inside(i) ? i : next_out[i + 1 - a];
    }
    std::optional<std::size_t> settled;
    for (std::size_t i = a; i < b; ++i) {
      if (!inside(i)) continue;
      const std::size_t out_i = next_out[i - a];
      bool ok = false;
      if (o.settle_hold_s <= 0.0) {
        ok = out_i == b;
      } else if (out_i == b) {
        // Inside to the segment's end: settled if a cut ends it (an operator's command or a
        // break-away ended the approach with the error inside), or if the hold fits before the
        // run's end.
        ok = b < n || run.t[i] + o.settle_hold_s <= tb;
      } else {
        ok = run.t[out_i] >= run.t[i] + o.settle_hold_s;
      }
      if (ok) {
        settled = i;
        break;
      }
    }
    std::optional<double> settling;
    if (settled) settling = run.t[*settled] - ta;
    if (!first_seen) {
      first_seen = true;
      first_settling_s = settling;
    }
    if (!settled) {
      out.push_back({PhaseKind::kApproach, ta, tb, std::nullopt});
      continue;
    }
    const double ts = run.t[*settled];
    if (*settled > a) out.push_back({PhaseKind::kApproach, ta, ts, settling});
    out.push_back({PhaseKind::kAlongside, ts, tb, std::nullopt});
  }
  // Rule 4: merge adjacent alongside or breakaway phases (approaches keep their settling time).
  std::vector<PhaseCut> merged;
  for (const PhaseCut& p : out) {
    if (!merged.empty() && merged.back().kind == p.kind && p.kind != PhaseKind::kApproach) {
      merged.back().end_s = p.end_s;
    } else {
      merged.push_back(p);
    }
  }
  return merged;
}

}  // namespace

WindowStats combine(const WindowStats& a, const WindowStats& b) {
  // Weighted mean of two means with counts na, nb (0 when both are empty).
  const auto wmean = [](double ma, std::size_t na, double mb, std::size_t nb) {
    const std::size_t n = na + nb;
    return n == 0 ? 0.0
                  : (ma * static_cast<double>(na) + mb * static_cast<double>(nb)) /
                        static_cast<double>(n);
  };
  WindowStats w;
  w.start_s = std::min(a.start_s, b.start_s);
  w.end_s = std::max(a.end_s, b.end_s);
  w.covered_s = a.covered_s + b.covered_s;
  const ErrorStats &ea = a.errors, &eb = b.errors;
  ErrorStats& e = w.errors;
  e.samples = ea.samples + eb.samples;
  e.mean_abs_along_m = wmean(ea.mean_abs_along_m, ea.samples, eb.mean_abs_along_m, eb.samples);
  e.mean_abs_across_m = wmean(ea.mean_abs_across_m, ea.samples, eb.mean_abs_across_m, eb.samples);
  e.mean_abs_heading_rad =
      wmean(ea.mean_abs_heading_rad, ea.samples, eb.mean_abs_heading_rad, eb.samples);
  e.mean_position_m = wmean(ea.mean_position_m, ea.samples, eb.mean_position_m, eb.samples);
  e.max_abs_along_m = std::max(ea.max_abs_along_m, eb.max_abs_along_m);
  e.max_abs_across_m = std::max(ea.max_abs_across_m, eb.max_abs_across_m);
  e.max_abs_heading_rad = std::max(ea.max_abs_heading_rad, eb.max_abs_heading_rad);
  e.max_position_m = std::max(ea.max_position_m, eb.max_position_m);
  const ThrustStats &ta = a.thrust, &tb = b.thrust;
  ThrustStats& t = w.thrust;
  t.commands = ta.commands + tb.commands;
  t.mean_abs_x_n = wmean(ta.mean_abs_x_n, ta.commands, tb.mean_abs_x_n, tb.commands);
  t.mean_abs_y_n = wmean(ta.mean_abs_y_n, ta.commands, tb.mean_abs_y_n, tb.commands);
  t.mean_abs_n_nm = wmean(ta.mean_abs_n_nm, ta.commands, tb.mean_abs_n_nm, tb.commands);
  t.max_abs_x_n = std::max(ta.max_abs_x_n, tb.max_abs_x_n);
  t.max_abs_y_n = std::max(ta.max_abs_y_n, tb.max_abs_y_n);
  t.max_abs_n_nm = std::max(ta.max_abs_n_nm, tb.max_abs_n_nm);
  t.impulse_x_ns = ta.impulse_x_ns + tb.impulse_x_ns;
  t.impulse_y_ns = ta.impulse_y_ns + tb.impulse_y_ns;
  t.impulse_n_nms = ta.impulse_n_nms + tb.impulse_n_nms;
  const SaturationStats &sa = a.saturation, &sb = b.saturation;
  SaturationStats& sat = w.saturation;
  sat.samples = sa.samples + sb.samples;
  sat.mean_fraction = wmean(sa.mean_fraction, sa.samples, sb.mean_fraction, sb.samples);
  sat.share_x = wmean(sa.share_x, sa.samples, sb.share_x, sb.samples);
  sat.share_y = wmean(sa.share_y, sa.samples, sb.share_y, sb.samples);
  sat.share_z = wmean(sa.share_z, sa.samples, sb.share_z, sb.samples);
  for (std::size_t i = 0; i < kModeCount; ++i) {
    w.modes.duration_s[i] = a.modes.duration_s[i] + b.modes.duration_s[i];
  }
  const FollowerCounters &ca = a.counters, &cb = b.counters;
  FollowerCounters& c = w.counters;
  c.reports_received = ca.reports_received + cb.reports_received;
  c.reports_rejected = ca.reports_rejected + cb.reports_rejected;
  c.reports_lost = ca.reports_lost + cb.reports_lost;
  c.reports_deadline_missed = ca.reports_deadline_missed + cb.reports_deadline_missed;
  c.reports_dds_lost = ca.reports_dds_lost + cb.reports_dds_lost;
  c.own_states_deadline_missed = ca.own_states_deadline_missed + cb.own_states_deadline_missed;
  c.commands_deadline_missed = ca.commands_deadline_missed + cb.commands_deadline_missed;
  c.setpoints_applied = ca.setpoints_applied + cb.setpoints_applied;
  c.setpoints_refused = ca.setpoints_refused + cb.setpoints_refused;
  c.setpoints_rejected = ca.setpoints_rejected + cb.setpoints_rejected;
  const LinkStats &la = a.link, &lb = b.link;
  LinkStats& l = w.link;
  l.received = la.received + lb.received;
  l.lost = la.lost + lb.lost;
  l.duplicates = la.duplicates + lb.duplicates;
  l.restarts = la.restarts + lb.restarts;
  l.gaps_over = la.gaps_over + lb.gaps_over;
  l.longest_gap_s = std::max(la.longest_gap_s, lb.longest_gap_s);
  if (la.mean_latency_s || lb.mean_latency_s) {
    const std::size_t na = la.mean_latency_s ? la.received : 0;
    const std::size_t nb = lb.mean_latency_s ? lb.received : 0;
    l.mean_latency_s =
        wmean(la.mean_latency_s.value_or(0.0), na, lb.mean_latency_s.value_or(0.0), nb);
    l.max_latency_s = std::max(la.max_latency_s.value_or(-kInf), lb.max_latency_s.value_or(-kInf));
  }
  return w;
}

void ReportOptions::validate() const {
  if (!(std::isfinite(settle_band_m) && settle_band_m > 0.0)) {
    throw OptionError("settle_band_m must be finite and > 0, got " + std::to_string(settle_band_m));
  }
  if (!(std::isfinite(settle_heading_band_rad) && settle_heading_band_rad >= 0.0)) {
    throw OptionError("settle_heading_band_rad must be finite and >= 0, got " +
                      std::to_string(settle_heading_band_rad));
  }
  if (!(std::isfinite(settle_hold_s) && settle_hold_s >= 0.0)) {
    throw OptionError("settle_hold_s must be finite and >= 0, got " +
                      std::to_string(settle_hold_s));
  }
  if (!(std::isfinite(gap_intervals) && gap_intervals > 1.0)) {
    throw OptionError("gap_intervals must be finite and > 1, got " + std::to_string(gap_intervals));
  }
  if (report_interval_s && !(std::isfinite(*report_interval_s) && *report_interval_s > 0.0)) {
    throw OptionError("report_interval_s must be finite and > 0, got " +
                      std::to_string(*report_interval_s));
  }
}

const std::array<ais::CoordinationMode, kModeCount>& report_modes() {
  using M = ais::CoordinationMode;
  static const std::array<M, kModeCount> modes = {M::kWaiting, M::kCoordinating, M::kPredicting,
                                                  M::kSafe,    M::kReentering,   M::kUnspecified};
  return modes;
}

std::string_view phase_name(PhaseKind k) {
  switch (k) {
    case PhaseKind::kApproach:
      return "approach";
    case PhaseKind::kAlongside:
      return "alongside";
    case PhaseKind::kBreakaway:
      return "breakaway";
  }
  return "unknown";
}

double ModeTimes::total_s() const {
  double t = 0.0;
  for (const double d : duration_s) t += d;
  return t;
}

double ModeTimes::share(ais::CoordinationMode m) const {
  const double total = total_s();
  return total > 0.0 ? duration_s[mode_index(m)] / total : 0.0;
}

Report analyse(const record::Voyage& v, const ReportOptions& o) {
  o.validate();
  Report rep;
  rep.options = o;
  rep.fleet = v.fleet;
  rep.log_notes = v.notes;
  rep.samples = {{"PositionReport", v.position_reports.size()},
                 {"StaticVoyageData", v.static_voyage_data.size()},
                 {"OwnShipState", v.own_ship_states.size()},
                 {"ThrustCommand", v.thrust_commands.size()},
                 {"StationSetpoint", v.station_setpoints.size()},
                 {"CoordinationStatus", v.coordination_statuses.size()}};

  // ---- t0 and the voyage's extent ----
  std::int64_t first_ns = std::numeric_limits<std::int64_t>::max();
  std::int64_t last_ns = std::numeric_limits<std::int64_t>::min();
  const auto extend = [&](std::int64_t t) {
    first_ns = std::min(first_ns, t);
    last_ns = std::max(last_ns, t);
  };
  for (const auto& s : v.position_reports) extend(stamped_time_ns(s));
  for (const auto& s : v.static_voyage_data) extend(stamped_time_ns(s));
  for (const auto& s : v.own_ship_states) extend(stamped_time_ns(s));
  for (const auto& s : v.thrust_commands) extend(stamped_time_ns(s));
  for (const auto& s : v.station_setpoints) extend(stamped_time_ns(s));
  for (const auto& s : v.coordination_statuses) extend(stamped_time_ns(s));
  const bool any = first_ns <= last_ns;
  rep.t0_unix_ns = any ? first_ns : 0;
  rep.t0_source = "first sample";
  if (const auto it = v.fleet.find("epoch_unix_ns"); it != v.fleet.end()) {
    if (const auto epoch = parse_int64(it->second); epoch && *epoch > 0) {
      rep.t0_unix_ns = *epoch;
      rep.t0_source = "fleet epoch_unix_ns";
    } else {
      rep.notes.push_back("fleet metadata epoch_unix_ns '" + it->second +
                          "' is not a positive integer: t0 is the first sample");
    }
  }
  const std::int64_t t0 = rep.t0_unix_ns;
  const auto secs = [t0](std::int64_t ns) { return static_cast<double>(ns - t0) * 1e-9; };
  rep.duration_s = any ? secs(last_ns) : 0.0;
  if (!any) rep.notes.push_back("the log holds no Alongside sample");

  // ---- runs: statuses by (vessel, follower id), split at a sequence restart ----
  std::vector<std::size_t> order(v.coordination_statuses.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return stamped_time_ns(v.coordination_statuses[a]) <
           stamped_time_ns(v.coordination_statuses[b]);
  });
  std::vector<RunData> runs;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> open;  // key -> runs index
  std::set<std::uint32_t> status_vessels;
  for (const std::size_t i : order) {
    const auto& st = v.coordination_statuses[i];
    status_vessels.insert(st.sample.vessel_mmsi);
    if (o.vessel_mmsi && st.sample.vessel_mmsi != *o.vessel_mmsi) continue;
    const auto key = std::make_pair(st.sample.vessel_mmsi, st.sample.follower_id);
    auto it = open.find(key);
    if (it == open.end() ||
        st.sample.sequence_number <= runs[it->second].statuses.back()->sequence_number) {
      runs.push_back(RunData{key.first, key.second, {}, {}, {}, {}, 0.0, 0.0});
      it = open.insert_or_assign(key, runs.size() - 1).first;
    }
    runs[it->second].statuses.push_back(&st.sample);
    runs[it->second].t.push_back(secs(stamped_time_ns(st)));
  }
  for (RunData& r : runs) {
    std::vector<double> dts;
    for (std::size_t i = 1; i < r.t.size(); ++i) dts.push_back(r.t[i] - r.t[i - 1]);
    r.start_s = r.t.front();
    r.end_s = r.t.back() + median(std::move(dts));
  }
  std::stable_sort(runs.begin(), runs.end(),
                   [](const RunData& a, const RunData& b) { return a.start_s < b.start_s; });

  // Commands to the run whose span holds their time.
  {
    std::vector<std::pair<double, const ais::ThrustCommand*>> cmds;
    for (const auto& c : v.thrust_commands) cmds.emplace_back(secs(stamped_time_ns(c)), &c.sample);
    std::stable_sort(cmds.begin(), cmds.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> outside;
    for (const auto& [t, c] : cmds) {
      if (o.vessel_mmsi && c->vessel_mmsi != *o.vessel_mmsi) continue;
      bool placed = false;
      for (RunData& r : runs) {
        if (r.vessel == c->vessel_mmsi && r.follower == c->follower_id && t >= r.start_s &&
            t < r.end_s) {
          r.commands.push_back(c);
          r.command_t.push_back(t);
          placed = true;
          break;
        }
      }
      if (!placed) ++outside[{c->vessel_mmsi, c->follower_id}];
    }
    for (const auto& [key, count] : outside) {
      rep.notes.push_back(std::to_string(count) + " ThrustCommand(s) of vessel " +
                          std::to_string(key.first) + " follower " + std::to_string(key.second) +
                          " outside every run's span (no status around them): not in the thrust "
                          "figures");
    }
  }

  // ---- roles ----
  std::set<std::uint32_t> leaders, vessels;
  if (o.leader_mmsi) leaders.insert(*o.leader_mmsi);
  for (const RunData& r : runs) {
    leaders.insert(r.statuses.front()->leader_mmsi);
    vessels.insert(r.vessel);
  }
  for (const auto& sp : v.station_setpoints) {
    if (sp.sample.leader_mmsi != 0) leaders.insert(sp.sample.leader_mmsi);
    vessels.insert(sp.sample.vessel_mmsi);
  }
  for (const auto& c : v.thrust_commands) vessels.insert(c.sample.vessel_mmsi);
  for (const auto& s : v.own_ship_states) vessels.insert(s.sample.position.mmsi);
  const auto role = [&](std::uint32_t mmsi) -> std::string {
    if (leaders.count(mmsi)) return "leader";
    if (vessels.count(mmsi)) return "vessel";
    return "traffic";
  };

  // ---- link of every reporting MMSI ----
  std::map<std::uint32_t, std::vector<const record::Stamped<ais::PositionReport>*>> by_mmsi;
  for (const auto& r : v.position_reports) by_mmsi[r.sample.mmsi].push_back(&r);
  std::map<std::uint32_t, std::vector<LinkSample>> link_by_mmsi;
  std::map<std::uint32_t, std::optional<double>> nominal_by_mmsi;
  for (const auto& [mmsi, reports] : by_mmsi) {
    std::vector<LinkSample>& samples = link_by_mmsi[mmsi];
    samples = link_samples(reports, t0);
    const std::optional<double> nominal =
        o.report_interval_s ? o.report_interval_s : nominal_interval(samples);
    nominal_by_mmsi[mmsi] = nominal;
    MmsiLink ml;
    ml.mmsi = mmsi;
    ml.role = role(mmsi);
    ml.nominal_interval_s = nominal;
    ml.link = link_stats(samples, -kInf, kInf, false, nominal, o.gap_intervals);
    rep.links.push_back(std::move(ml));
  }
  std::optional<std::uint32_t> main_leader = o.leader_mmsi;
  if (!main_leader && !runs.empty()) main_leader = runs.front().statuses.front()->leader_mmsi;
  if (main_leader) {
    if (const auto it = nominal_by_mmsi.find(*main_leader); it != nominal_by_mmsi.end()) {
      rep.leader_nominal_interval_s = it->second;
    }
  }

  // ---- per run: phases and figures ----
  static const std::vector<LinkSample> kNoLink;
  for (std::size_t ri = 0; ri < runs.size(); ++ri) {
    const RunData& rd = runs[ri];
    Run run;
    run.number = static_cast<int>(ri) + 1;
    run.vessel_mmsi = rd.vessel;
    run.follower_id = rd.follower;
    const ais::CoordinationStatus& first = *rd.statuses.front();
    run.leader_mmsi = first.leader_mmsi;
    run.first_sequence = first.sequence_number;
    run.last_sequence = rd.statuses.back()->sequence_number;
    run.scheme = first.scheme;
    run.feedback = first.feedback;
    for (std::size_t i = 1; i < rd.statuses.size(); ++i) {
      if (rd.statuses[i]->leader_mmsi != rd.statuses[i - 1]->leader_mmsi) {
        run.notes.push_back(
            "leader_mmsi changes from " + std::to_string(rd.statuses[i - 1]->leader_mmsi) + " to " +
            std::to_string(rd.statuses[i]->leader_mmsi) + " at t = " + fmt_s(rd.t[i]) +
            " s: the link figures follow " + std::to_string(run.leader_mmsi) + " only");
      }
      if (rd.statuses[i]->scheme != rd.statuses[i - 1]->scheme) {
        run.notes.push_back("scheme switched at t = " + fmt_s(rd.t[i]) + " s");
      }
    }
    const auto link_it = link_by_mmsi.find(run.leader_mmsi);
    const std::vector<LinkSample>& leader_link =
        link_it != link_by_mmsi.end() ? link_it->second : kNoLink;
    const std::optional<double> nominal = o.report_interval_s ? o.report_interval_s
                                          : link_it != link_by_mmsi.end()
                                              ? nominal_by_mmsi[run.leader_mmsi]
                                              : std::nullopt;
    if (leader_link.empty()) {
      run.notes.push_back("no PositionReport of the leader " + std::to_string(run.leader_mmsi) +
                          " in the log: no link figures from the recorder's side");
    }

    // Rule 1: the cuts.
    std::vector<std::size_t> cuts = {0};
    for (std::size_t i = 1; i < rd.statuses.size(); ++i) {
      if (rd.statuses[i]->broken_away != rd.statuses[i - 1]->broken_away) cuts.push_back(i);
    }
    std::vector<std::pair<double, const ais::StationSetpoint*>> sps;
    for (const auto& sp : v.station_setpoints) {
      if (sp.sample.vessel_mmsi == rd.vessel)
        sps.emplace_back(secs(stamped_time_ns(sp)), &sp.sample);
    }
    std::stable_sort(sps.begin(), sps.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t k = 0; k < sps.size(); ++k) {
      const auto [t_sp, sp] = sps[k];
      if (sp->action != ais::StationAction::kApproach &&
          sp->action != ais::StationAction::kSetStation) {
        continue;
      }
      if (!(t_sp >= rd.start_s && t_sp < rd.end_s)) continue;
      const double t_next = k + 1 < sps.size() ? sps[k + 1].first : kInf;
      const auto after =
          std::upper_bound(rd.t.begin(), rd.t.end(), t_sp) - rd.t.begin();  // first t > t_sp
      const std::uint64_t base =
          after > 0 ? rd.statuses[static_cast<std::size_t>(after - 1)]->setpoints_applied : 0;
      std::optional<std::size_t> cut;
      for (auto j = static_cast<std::size_t>(after); j < rd.statuses.size() && rd.t[j] < t_next;
           ++j) {
        if (rd.statuses[j]->setpoints_applied > base) {
          cut = j;
          break;
        }
      }
      const std::string what = "setpoint " + std::to_string(sp->sequence_number) + " (" +
                               std::string(ais::station_action_name(sp->action)) +
                               ") at t = " + fmt_s(t_sp) + " s";
      if (!cut) {
        run.notes.push_back(what +
                            ": not applied by the follower (refused or rejected): no new "
                            "phase");
      } else if (!rd.statuses[*cut]->broken_away) {
        cuts.push_back(*cut);
      }
    }
    std::sort(cuts.begin(), cuts.end());
    cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());

    bool first_seen = false;
    const std::vector<PhaseCut> pcs = phase_cuts(rd, cuts, o, run.settling_time_s, first_seen);
    std::map<PhaseKind, int> numbers;
    for (const PhaseCut& pc : pcs) {
      Phase ph;
      ph.kind = pc.kind;
      ph.number = ++numbers[pc.kind];
      ph.settling_time_s = pc.settling_time_s;
      ph.stats = window_stats(rd, pc.start_s, pc.end_s, leader_link, nominal, o);
      run.phases.push_back(std::move(ph));
    }
    run.whole = window_stats(rd, rd.start_s, rd.end_s, leader_link, nominal, o);
    for (const PhaseKind kind :
         {PhaseKind::kApproach, PhaseKind::kAlongside, PhaseKind::kBreakaway}) {
      std::optional<WindowStats> all;
      for (const Phase& ph : run.phases) {
        if (ph.kind == kind) all = all ? combine(*all, ph.stats) : ph.stats;
      }
      if (all) run.by_kind.emplace_back(kind, *all);
    }
    if (!first_seen) {
      run.notes.push_back("broken away for the whole run: no approach, no settling time");
    }

    for (std::size_t i = 0; i < rd.statuses.size(); ++i) {
      const ais::CoordinationStatus& s = *rd.statuses[i];
      run.statuses.push_back({rd.t[i], s.along_error_m, s.across_error_m, s.heading_error_rad,
                              std::hypot(s.along_error_m, s.across_error_m), s.mode,
                              s.broken_away});
    }
    for (std::size_t i = 0; i < rd.commands.size(); ++i) {
      const ais::ThrustCommand& c = *rd.commands[i];
      run.commands.push_back({rd.command_t[i], c.force_x_n, c.force_y_n, c.moment_z_nm});
    }
    for (const LinkSample& ls : leader_link) {
      if (!ls.duplicate && ls.t_s >= rd.start_s && ls.t_s < rd.end_s) {
        run.leader_report_t_s.push_back(ls.t_s);
      }
    }
    run.leader_nominal_interval_s = nominal;
    if (rd.commands.empty()) {
      run.notes.push_back("no ThrustCommand of vessel " + std::to_string(rd.vessel) + " follower " +
                          std::to_string(rd.follower) + " in the run: no thrust figures");
    }
    rep.runs.push_back(std::move(run));
  }
  if (rep.runs.empty()) {
    if (v.coordination_statuses.empty()) {
      rep.no_runs_reason =
          "the log has no CoordinationStatus (no follower ran, or its topic was not recorded): "
          "no errors, phases, settling time, thrust or saturation figures; the link and the "
          "tracks are reported";
    } else {
      std::string have;
      for (const std::uint32_t m : status_vessels)
        have += (have.empty() ? "" : ", ") + std::to_string(m);
      rep.no_runs_reason = "no CoordinationStatus of vessel " +
                           std::to_string(o.vessel_mmsi.value_or(0)) + " (the log has vessel(s) " +
                           have + ")";
    }
  }

  // ---- tracks on the local NED plane ----
  {
    const auto lat = v.fleet.find("origin_lat_deg"), lon = v.fleet.find("origin_lon_deg");
    if (lat != v.fleet.end() && lon != v.fleet.end()) {
      const auto la = parse_double(lat->second), lo = parse_double(lon->second);
      if (la && lo && valid_position(*la, *lo)) {
        rep.origin_lat_deg = la;
        rep.origin_lon_deg = lo;
        rep.origin_source = "fleet metadata";
      } else {
        rep.notes.push_back("fleet metadata origin '" + lat->second + "', '" + lon->second +
                            "' is not a position: the origin is taken from the reports");
      }
    }
    const auto earliest_report = [&](bool leader_only) -> const ais::PositionReport* {
      const ais::PositionReport* best = nullptr;
      std::int64_t best_t = 0;
      for (const auto& r : v.position_reports) {
        if (leader_only && !leaders.count(r.sample.mmsi)) continue;
        if (!valid_position(r.sample.latitude_deg, r.sample.longitude_deg)) continue;
        if (!best || stamped_time_ns(r) < best_t) {
          best = &r.sample;
          best_t = stamped_time_ns(r);
        }
      }
      if (!leader_only && !best) {
        for (const auto& s : v.own_ship_states) {
          const ais::PositionReport& p = s.sample.position;
          if (!valid_position(p.latitude_deg, p.longitude_deg)) continue;
          if (!best || stamped_time_ns(s) < best_t) {
            best = &p;
            best_t = stamped_time_ns(s);
          }
        }
      }
      return best;
    };
    if (!rep.origin_lat_deg) {
      if (const ais::PositionReport* p = earliest_report(true)) {
        rep.origin_lat_deg = p->latitude_deg;
        rep.origin_lon_deg = p->longitude_deg;
        rep.origin_source = "first leader report";
      } else if (const ais::PositionReport* q = earliest_report(false)) {
        rep.origin_lat_deg = q->latitude_deg;
        rep.origin_lon_deg = q->longitude_deg;
        rep.origin_source = "first report";
      }
    }
    if (rep.origin_lat_deg) {
      const ais::LocalNedFrame frame(ais::GeoPoint{*rep.origin_lat_deg, *rep.origin_lon_deg});
      std::map<std::uint32_t, Track> own;
      std::map<std::uint32_t, std::size_t> bad_own;
      for (const auto& s : v.own_ship_states) {
        const ais::PositionReport& p = s.sample.position;
        if (!valid_position(p.latitude_deg, p.longitude_deg)) {
          ++bad_own[p.mmsi];
          continue;
        }
        Track& tr = own[p.mmsi];
        tr.mmsi = p.mmsi;
        tr.role = "vessel";
        tr.source = "OwnShipState";
        const Eigen::Vector2d ne = frame.to_ned_2d({p.latitude_deg, p.longitude_deg});
        tr.points.push_back({secs(stamped_time_ns(s)), ne.x(), ne.y()});
      }
      std::map<std::uint32_t, Track> ais_tracks;
      std::map<std::uint32_t, std::size_t> bad;
      for (const auto& r : v.position_reports) {
        const ais::PositionReport& p = r.sample;
        if (own.count(p.mmsi)) continue;
        if (!valid_position(p.latitude_deg, p.longitude_deg)) {
          ++bad[p.mmsi];
          continue;
        }
        Track& tr = ais_tracks[p.mmsi];
        tr.mmsi = p.mmsi;
        tr.role = role(p.mmsi);
        tr.source = "PositionReport";
        const Eigen::Vector2d ne = frame.to_ned_2d({p.latitude_deg, p.longitude_deg});
        tr.points.push_back({secs(stamped_time_ns(r)), ne.x(), ne.y()});
      }
      for (auto* tracks : {&ais_tracks, &own}) {
        for (auto& [mmsi, tr] : *tracks) {
          std::stable_sort(tr.points.begin(), tr.points.end(),
                           [](const TrackPoint& a, const TrackPoint& b) { return a.t_s < b.t_s; });
          rep.tracks.push_back(std::move(tr));
        }
      }
      for (const auto& [mmsi, count] : bad) {
        rep.notes.push_back(std::to_string(count) + " PositionReport(s) of " +
                            std::to_string(mmsi) +
                            " without a valid position (n/a or out of range): not in the track");
      }
      for (const auto& [mmsi, count] : bad_own) {
        rep.notes.push_back(std::to_string(count) + " OwnShipState(s) of " + std::to_string(mmsi) +
                            " without a valid position: not in the track");
      }
    } else if (any) {
      rep.notes.push_back("no valid position in the log: no tracks");
    }
  }
  return rep;
}

}  // namespace alongside::report
