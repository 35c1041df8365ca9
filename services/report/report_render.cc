// alongside-report's markdown, JSON and gnuplot outputs (see report_render.h).
//
// The figures are drawn by gnuplot (Debian's gnuplot-nox, as alongside-sim's figures) from
// whitespace-separated data files written beside the script, so that report.gp can be rerun.
// gnuplot runs through service::run_gnuplot (services/common/gnuplot.h), as alongside-sim's.

#include "services/report/report_render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "services/common/gnuplot.h"

namespace alongside::report {
namespace {

namespace fs = std::filesystem;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::string num(double v, int decimals = 3) {
  if (!std::isfinite(v)) return "n/a";
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
  return buf.data();
}

std::string opt_num(const std::optional<double>& v, int decimals = 3) {
  return v ? num(*v, decimals) : "n/a";
}

std::string pct(double share) { return num(100.0 * share, 1); }

std::string phase_label(const Phase& p) {
  return std::string(phase_name(p.kind)) + " " + std::to_string(p.number);
}

// Markdown table cell text: '|' and line breaks would break the table.
std::string cell(std::string s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

// The first `text_columns` columns left-aligned, the numbers after them right-aligned.
void table_header(std::ostream& os, const std::vector<std::string>& cols,
                  std::size_t text_columns = 1) {
  os << "|";
  for (const auto& c : cols) os << " " << c << " |";
  os << "\n|";
  for (std::size_t i = 0; i < cols.size(); ++i) os << (i < text_columns ? "---|" : "---:|");
  os << "\n";
}

void table_row(std::ostream& os, const std::vector<std::string>& cells) {
  os << "|";
  for (const auto& c : cells) os << " " << cell(c) << " |";
  os << "\n";
}

// (label, window) rows of a run: every phase, then the whole run.
std::vector<std::pair<std::string, const WindowStats*>> rows_of(const Run& run) {
  std::vector<std::pair<std::string, const WindowStats*>> rows;
  for (const Phase& p : run.phases) rows.emplace_back(phase_label(p), &p.stats);
  // Every phase of a kind combined, where the run has more than one of it.
  for (const auto& [kind, stats] : run.by_kind) {
    const auto n = std::count_if(run.phases.begin(), run.phases.end(),
                                 [k = kind](const Phase& p) { return p.kind == k; });
    if (n > 1) rows.emplace_back("all " + std::string(phase_name(kind)), &stats);
  }
  rows.emplace_back("whole run", &run.whole);
  return rows;
}

void markdown_run(std::ostream& os, const Report& rep, const Run& run) {
  os << "## Run " << run.number << ": vessel " << run.vessel_mmsi << ", follower "
     << run.follower_id << "\n\n"
     << "Leader " << run.leader_mmsi << "; scheme " << ais::scheme_name(run.scheme) << ", feedback "
     << ais::feedback_name(run.feedback) << "; statuses " << run.whole.errors.samples
     << " (sequence " << run.first_sequence << " to " << run.last_sequence << "), thrust commands "
     << run.whole.thrust.commands << "; t = " << num(run.whole.start_s) << " s to "
     << num(run.whole.end_s) << " s (" << num(run.whole.duration_s()) << " s). Settling time "
     << (run.settling_time_s ? num(*run.settling_time_s) + " s" : std::string("n/a (not settled)"))
     << " (band " << num(rep.options.settle_band_m) << " m, held " << num(rep.options.settle_hold_s)
     << " s).\n\n";

  os << "### Phases\n\n";
  table_header(os, {"phase", "start (s)", "end (s)", "duration (s)", "settling time (s)"});
  for (const Phase& p : run.phases) {
    table_row(os,
              {phase_label(p), num(p.stats.start_s), num(p.stats.end_s), num(p.stats.duration_s()),
               p.kind == PhaseKind::kApproach
                   ? (p.settling_time_s ? num(*p.settling_time_s) : "not settled")
                   : ""});
  }

  os << "\n### Errors (Table 3.4 form: mean and max absolute error)\n\n";
  table_header(os, {"phase", "samples", "mean \\|along\\| (m)", "max \\|along\\| (m)",
                    "mean \\|across\\| (m)", "max \\|across\\| (m)", "mean \\|heading\\| (deg)",
                    "max \\|heading\\| (deg)", "mean \\|e\\| (m)", "max \\|e\\| (m)"});
  for (const auto& [label, w] : rows_of(run)) {
    const ErrorStats& e = w->errors;
    table_row(os, {label, std::to_string(e.samples), num(e.mean_abs_along_m, 4),
                   num(e.max_abs_along_m, 4), num(e.mean_abs_across_m, 4),
                   num(e.max_abs_across_m, 4), num(e.mean_abs_heading_rad * kDegPerRad, 3),
                   num(e.max_abs_heading_rad * kDegPerRad, 3), num(e.mean_position_m, 4),
                   num(e.max_position_m, 4)});
  }

  os << "\n### Thrust and saturation (body frame: X surge, Y sway, N yaw)\n\n";
  table_header(os, {"phase", "commands", "mean \\|X\\| (N)", "mean \\|Y\\| (N)",
                    "mean \\|N\\| (N m)", "max \\|X\\| (N)", "max \\|Y\\| (N)", "max \\|N\\| (N m)",
                    "impulse X (N s)", "impulse Y (N s)", "impulse N (N m s)", "saturation (mean)",
                    "saturated X (%)", "saturated Y (%)", "saturated N (%)"});
  for (const auto& [label, w] : rows_of(run)) {
    const ThrustStats& t = w->thrust;
    const SaturationStats& s = w->saturation;
    table_row(os,
              {label, std::to_string(t.commands), num(t.mean_abs_x_n), num(t.mean_abs_y_n),
               num(t.mean_abs_n_nm), num(t.max_abs_x_n), num(t.max_abs_y_n), num(t.max_abs_n_nm),
               num(t.impulse_x_ns), num(t.impulse_y_ns), num(t.impulse_n_nms), num(s.mean_fraction),
               pct(s.share_x), pct(s.share_y), pct(s.share_z)});
  }

  os << "\n### Link and modes\n\n"
     << "Recorder's view of the leader's reports (nominal interval "
     << (run.leader_nominal_interval_s ? num(*run.leader_nominal_interval_s, 4) + " s"
                                       : std::string("unknown"))
     << "; a gap is longer than " << num(rep.options.gap_intervals, 1)
     << " intervals); the follower's own counters (increments over the phase); time shares of "
        "the follower's modes.\n\n";
  std::vector<std::string> cols = {"phase",
                                   "leader reports",
                                   "lost",
                                   "longest gap (s)",
                                   "gaps",
                                   "follower: received / lost / rejected",
                                   "deadline missed: reports / own states / commands"};
  for (const auto m : report_modes())
    cols.push_back(std::string(ais::coordination_mode_name(m)) + " (%)");
  table_header(os, cols);
  for (const auto& [label, w] : rows_of(run)) {
    const LinkStats& l = w->link;
    const FollowerCounters& c = w->counters;
    std::vector<std::string> cells = {label,
                                      std::to_string(l.received),
                                      std::to_string(l.lost),
                                      num(l.longest_gap_s),
                                      std::to_string(l.gaps_over),
                                      std::to_string(c.reports_received) + " / " +
                                          std::to_string(c.reports_lost) + " / " +
                                          std::to_string(c.reports_rejected),
                                      std::to_string(c.reports_deadline_missed) + " / " +
                                          std::to_string(c.own_states_deadline_missed) + " / " +
                                          std::to_string(c.commands_deadline_missed)};
    for (const auto m : report_modes()) cells.push_back(pct(w->modes.share(m)));
    table_row(os, cells);
  }
  if (!run.notes.empty()) {
    os << "\nNotes:\n\n";
    for (const auto& n : run.notes) os << "- " << n << "\n";
  }
  os << "\n";
}

// ---- gnuplot ----

std::string gp_string(std::string_view s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string gp_num(double v) {
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.17g", v);
  std::string s = buf.data();
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

// Okabe-Ito colours.
constexpr std::string_view kBlue = "#0072B2", kVermillion = "#D55E00", kGreen = "#009E73",
                           kPurple = "#CC79A7", kOrange = "#E69F00", kSky = "#56B4E9",
                           kBlack = "#000000", kGrey = "#999999";

std::string_view mode_colour(ais::CoordinationMode m) {
  switch (m) {
    case ais::CoordinationMode::kCoordinating:
      return kGreen;
    case ais::CoordinationMode::kPredicting:
      return kOrange;
    case ais::CoordinationMode::kSafe:
      return kVermillion;
    case ais::CoordinationMode::kReentering:
      return kSky;
    case ais::CoordinationMode::kWaiting:
      return kGrey;
    case ais::CoordinationMode::kUnspecified:
      break;
  }
  return kBlack;
}

std::string_view phase_colour(PhaseKind k) {
  switch (k) {
    case PhaseKind::kApproach:
      return "#fff3d6";
    case PhaseKind::kAlongside:
      return "#e3f4ec";
    case PhaseKind::kBreakaway:
      return "#fbe3e3";
  }
  return "#ffffff";
}

struct ScriptContext {
  std::ostringstream os;
  std::vector<std::string> formats;
  std::vector<PlotFigure> figures;
};

void begin_figure(ScriptContext& c, const std::string& stem, const std::string& title,
                  int height_px) {
  c.os << "# ---- " << stem << ": " << title << " ----\n"
       << "do for [fmt in \"";
  for (std::size_t i = 0; i < c.formats.size(); ++i) c.os << (i ? " " : "") << c.formats[i];
  c.os << "\"] {\n"
       << "  reset\n"
       << "  if (fmt eq \"png\") {\n"
       << "    set terminal pngcairo size 1200," << height_px
       << " enhanced font \"DejaVu Sans,11\"\n"
       << "  } else {\n"
       << "    set terminal svg size 1200," << height_px
       << " dynamic enhanced font \"DejaVu Sans,11\" background rgb \"white\"\n"
       << "  }\n"
       << "  set output " << gp_string(stem) << ".\".\".fmt\n"
       << "  set grid back lc rgb \"#e0e0e0\"\n"
       << "  set format x \"%g\"\n  set format y \"%g\"\n";
  PlotFigure f;
  f.title = title;
  f.stem = stem;
  c.figures.push_back(std::move(f));
}

void end_figure(ScriptContext& c) { c.os << "  unset output\n}\n\n"; }

// Light background rectangles for the run's phases (in every panel of a time figure).
void phase_objects(ScriptContext& c, const Run& run) {
  int id = 1;
  for (const Phase& p : run.phases) {
    c.os << "  set object " << id++ << " rect from " << gp_num(p.stats.start_s) << ", graph 0 to "
         << gp_num(p.stats.end_s) << ", graph 1 behind fc rgb \"" << phase_colour(p.kind)
         << "\" fs solid 1.0 noborder\n";
  }
}

void xy_figure(ScriptContext& c, const Report& rep, const fs::path& dir) {
  // The formation's tracks (leader and vessels); traffic only when there is no formation track,
  // since far-off traffic would shrink the formation to a dot.
  std::vector<const Track*> drawn;
  for (const Track& t : rep.tracks) {
    if (t.role != "traffic") drawn.push_back(&t);
  }
  if (drawn.empty()) {
    for (const Track& t : rep.tracks) drawn.push_back(&t);
  }
  if (drawn.empty()) return;
  std::ostringstream data;
  data << "# east_m north_m t_s; one block per track (gnuplot index), see report.gp\n";
  for (const Track* tp : drawn) {
    const Track& t = *tp;
    data << "# track " << t.mmsi << " " << t.role << " " << t.source << "\n";
    for (const TrackPoint& p : t.points) {
      data << gp_num(p.east_m) << " " << gp_num(p.north_m) << " " << gp_num(p.t_s) << "\n";
    }
    data << "\n\n";
  }
  write_file(dir / "tracks.dat", data.str());
  const std::string origin = rep.origin_lat_deg ? num(*rep.origin_lat_deg, 5) + " N, " +
                                                      num(*rep.origin_lon_deg, 5) + " E (" +
                                                      rep.origin_source + ")"
                                                : "";
  // The tracks' extent, widened to the plot area's shape (width / height = kAspect): with equal
  // scaling a narrow track would else give a narrow figure with unreadable tics.
  constexpr double kAspect = 1.3;
  double e_lo = 1e300, e_hi = -1e300, n_lo = 1e300, n_hi = -1e300;
  for (const Track* t : drawn) {
    for (const TrackPoint& p : t->points) {
      e_lo = std::min(e_lo, p.east_m), e_hi = std::max(e_hi, p.east_m);
      n_lo = std::min(n_lo, p.north_m), n_hi = std::max(n_hi, p.north_m);
    }
  }
  double span_e = std::max(1.08 * (e_hi - e_lo), 1.0), span_n = std::max(1.08 * (n_hi - n_lo), 1.0);
  span_e = std::max(span_e, kAspect * span_n);
  span_n = std::max(span_n, span_e / kAspect);
  const double e_mid = 0.5 * (e_lo + e_hi), n_mid = 0.5 * (n_lo + n_hi);
  begin_figure(c, "xy", "tracks in the local NED plane", 900);
  c.os << "  set title " << gp_string("tracks, local NED plane about " + origin) << " noenhanced\n"
       << "  set size ratio -1  # equal scaling: 1 m east is 1 m north\n"
       << "  set xrange [" << gp_num(e_mid - 0.5 * span_e) << ":" << gp_num(e_mid + 0.5 * span_e)
       << "]\n  set yrange [" << gp_num(n_mid - 0.5 * span_n) << ":" << gp_num(n_mid + 0.5 * span_n)
       << "]\n"
       << "  set xlabel \"east (m)\"\n  set ylabel \"north (m)\"\n"
       << "  set key outside bottom center horizontal box opaque noenhanced\n"
       << "  plot ";
  static constexpr std::array<std::string_view, 4> kTraffic = {kPurple, kSky, kOrange, kGrey};
  std::size_t traffic = 0;
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    const Track& t = *drawn[i];
    const std::string_view colour = t.role == "leader"   ? kBlack
                                    : t.role == "vessel" ? kBlue
                                                         : kTraffic[traffic++ % kTraffic.size()];
    c.os << (i ? ", \\\n       " : "") << "'tracks.dat' index " << i
         << " using 1:2 with lines lw 1.5 lc rgb \"" << colour << "\" title "
         << gp_string(t.role + " " + std::to_string(t.mmsi) + " (" + t.source + ")")
         << ", '' index " << i << " every ::0::0 using 1:2 with points pt 7 ps 1.2 lc rgb \""
         << colour << "\" notitle";
  }
  c.os << "\n";
  end_figure(c);
}

void run_figures(ScriptContext& c, const Report& rep, const Run& run, const fs::path& dir) {
  const std::string prefix = "run" + std::to_string(run.number);
  const std::string who = "run " + std::to_string(run.number) + ", vessel " +
                          std::to_string(run.vessel_mmsi) + " follower " +
                          std::to_string(run.follower_id);
  const double t_lo = run.whole.start_s, t_hi = run.whole.end_s > t_lo ? run.whole.end_s : t_lo + 1;
  {
    std::ostringstream data;
    data << "# t_s along_m across_m heading_deg position_m mode broken_away\n";
    for (const StatusPoint& p : run.statuses) {
      data << gp_num(p.t_s) << " " << gp_num(p.along_m) << " " << gp_num(p.across_m) << " "
           << gp_num(p.heading_rad * kDegPerRad) << " " << gp_num(p.position_m) << " "
           << static_cast<int>(p.mode) << " " << (p.broken_away ? 1 : 0) << "\n";
    }
    write_file(dir / (prefix + "_status.dat"), data.str());
  }
  // Errors vs time.
  begin_figure(c, prefix + "_errors", "errors vs time, " + who, 900);
  c.os << "  set multiplot layout 3,1 title "
       << gp_string("errors x - x_r in the leader's frame, " + who +
                    " (background: approach / alongside / breakaway)")
       << " noenhanced\n"
       << "  set xrange [" << gp_num(t_lo) << ":" << gp_num(t_hi) << "]\n"
       << "  set lmargin 12\n  set key top right opaque box\n";
  phase_objects(c, run);
  const std::string status = "'" + prefix + "_status.dat'";
  c.os << "  set ylabel \"along, across (m)\"\n  unset xlabel\n"
       << "  plot " << status << " using 1:2 with lines lw 1.5 lc rgb \"" << kBlue
       << "\" title \"along\", '' using 1:3 with lines lw 1.5 lc rgb \"" << kVermillion
       << "\" title \"across\"\n"
       << "  set ylabel \"|e| (m)\"\n"
       << "  plot " << status << " using 1:5 with lines lw 1.5 lc rgb \"" << kGreen
       << "\" title \"|e|\", " << gp_num(rep.options.settle_band_m)
       << " with lines dt (8,4) lc rgb \"" << kBlack << "\" title \"settle band\"\n"
       << "  set ylabel \"heading (deg)\"\n  set xlabel \"t (s)\"\n"
       << "  plot " << status << " using 1:4 with lines lw 1.5 lc rgb \"" << kPurple
       << "\" title \"heading\"\n"
       << "  unset multiplot\n";
  end_figure(c);

  // Thrust vs time.
  if (!run.commands.empty()) {
    std::ostringstream data;
    data << "# t_s x_n y_n n_nm\n";
    for (const CommandPoint& p : run.commands) {
      data << gp_num(p.t_s) << " " << gp_num(p.x_n) << " " << gp_num(p.y_n) << " " << gp_num(p.n_nm)
           << "\n";
    }
    write_file(dir / (prefix + "_thrust.dat"), data.str());
    const std::string file = "'" + prefix + "_thrust.dat'";
    begin_figure(c, prefix + "_thrust", "thrust vs time, " + who, 900);
    c.os << "  set multiplot layout 3,1 title "
         << gp_string("commanded thrust (body frame), " + who) << " noenhanced\n"
         << "  set xrange [" << gp_num(t_lo) << ":" << gp_num(t_hi) << "]\n"
         << "  set lmargin 12\n  unset key\n";
    phase_objects(c, run);
    c.os << "  unset xlabel\n  set ylabel \"surge X (N)\"\n  plot " << file
         << " using 1:2 with steps lw 1.5 lc rgb \"" << kBlue << "\"\n"
         << "  set ylabel \"sway Y (N)\"\n  plot " << file
         << " using 1:3 with steps lw 1.5 lc rgb \"" << kVermillion << "\"\n"
         << "  set ylabel \"yaw N (N m)\"\n  set xlabel \"t (s)\"\n  plot " << file
         << " using 1:4 with steps lw 1.5 lc rgb \"" << kGreen << "\"\n"
         << "  unset multiplot\n";
    end_figure(c);
  }

  // Link timeline: mode bands, report arrivals and the interval since the previous report.
  {
    std::ostringstream modes;
    modes << "# t_mid_s y half_width_s half_height mode (colour by mode: report.gp)\n";
    for (std::size_t i = 0; i < run.statuses.size();) {
      std::size_t j = i;
      while (j + 1 < run.statuses.size() && run.statuses[j + 1].mode == run.statuses[i].mode) ++j;
      const double a = run.statuses[i].t_s;
      const double b = j + 1 < run.statuses.size() ? run.statuses[j + 1].t_s : run.whole.end_s;
      modes << gp_num(0.5 * (a + b)) << " 0.5 " << gp_num(0.5 * (b - a)) << " 0.5 "
            << static_cast<int>(run.statuses[i].mode) << "\n";
      i = j + 1;
    }
    write_file(dir / (prefix + "_modes.dat"), modes.str());
    std::ostringstream reports;
    reports << "# t_s interval_since_previous_s\n";
    for (std::size_t i = 0; i < run.leader_report_t_s.size(); ++i) {
      reports << gp_num(run.leader_report_t_s[i]) << " "
              << (i ? gp_num(run.leader_report_t_s[i] - run.leader_report_t_s[i - 1])
                    : std::string("NaN"))
              << "\n";
    }
    write_file(dir / (prefix + "_reports.dat"), reports.str());
    const bool have_reports = run.leader_report_t_s.size() >= 2;
    begin_figure(c, prefix + "_link", "link timeline, " + who, have_reports ? 700 : 400);
    c.os << "  set multiplot layout " << (have_reports ? 2 : 1) << ",1 title "
         << gp_string("link timeline, " + who + ": follower mode and leader " +
                      std::to_string(run.leader_mmsi) + "'s reports")
         << " noenhanced\n"
         << "  set xrange [" << gp_num(t_lo) << ":" << gp_num(t_hi) << "]\n"
         << "  set lmargin at screen 0.08\n  set rmargin at screen 0.78  # panels aligned\n"
         << "  set yrange [0:1]\n  unset ytics\n  set ylabel \"mode\"\n"
         << "  set key outside right top box opaque\n";
    if (!have_reports) c.os << "  set xlabel \"t (s)\"\n";
    c.os << "  plot ";
    bool first = true;
    for (const auto m : report_modes()) {
      c.os << (first ? "" : ", \\\n       ") << "'" << prefix << "_modes.dat' using "
           << "($5 == " << static_cast<int>(m) << " ? $1 : NaN):2:3:4 with boxxyerror fs solid "
           << "1.0 noborder lc rgb \"" << mode_colour(m) << "\" title \""
           << ais::coordination_mode_name(m) << "\"";
      first = false;
    }
    c.os << "\n";
    if (have_reports) {
      c.os << "  set autoscale y\n  set ytics\n  set ylabel \"report interval (s)\"\n"
           << "  set key inside top left box opaque\n"
           << "  set xlabel \"t (s)\"\n"
           << "  plot '" << prefix << "_reports.dat' using 1:2 with impulses lc rgb \"" << kBlue
           << "\" title \"interval since the previous report\"";
      if (run.leader_nominal_interval_s) {
        c.os << ", " << gp_num(rep.options.gap_intervals * *run.leader_nominal_interval_s)
             << " with lines dt (8,4) lc rgb \"" << kVermillion << "\" title "
             << gp_string("gap threshold (" + num(rep.options.gap_intervals, 1) +
                          " nominal intervals)");
      }
      c.os << "\n";
    }
    c.os << "  unset multiplot\n";
    end_figure(c);
  }
}

nlohmann::json opt_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json window_json(const WindowStats& w) {
  nlohmann::json j;
  j["start_s"] = w.start_s;
  j["end_s"] = w.end_s;
  j["duration_s"] = w.duration_s();
  const ErrorStats& e = w.errors;
  j["errors"] = {{"samples", e.samples},
                 {"mean_abs_along_m", e.mean_abs_along_m},
                 {"max_abs_along_m", e.max_abs_along_m},
                 {"mean_abs_across_m", e.mean_abs_across_m},
                 {"max_abs_across_m", e.max_abs_across_m},
                 {"mean_abs_heading_rad", e.mean_abs_heading_rad},
                 {"max_abs_heading_rad", e.max_abs_heading_rad},
                 {"mean_abs_heading_deg", e.mean_abs_heading_rad * kDegPerRad},
                 {"max_abs_heading_deg", e.max_abs_heading_rad * kDegPerRad},
                 {"mean_position_m", e.mean_position_m},
                 {"max_position_m", e.max_position_m}};
  const ThrustStats& t = w.thrust;
  j["thrust"] = {{"commands", t.commands},         {"mean_abs_x_n", t.mean_abs_x_n},
                 {"mean_abs_y_n", t.mean_abs_y_n}, {"mean_abs_n_nm", t.mean_abs_n_nm},
                 {"max_abs_x_n", t.max_abs_x_n},   {"max_abs_y_n", t.max_abs_y_n},
                 {"max_abs_n_nm", t.max_abs_n_nm}, {"impulse_x_ns", t.impulse_x_ns},
                 {"impulse_y_ns", t.impulse_y_ns}, {"impulse_n_nms", t.impulse_n_nms}};
  const SaturationStats& s = w.saturation;
  j["saturation"] = {{"samples", s.samples},
                     {"mean_fraction", s.mean_fraction},
                     {"share_x", s.share_x},
                     {"share_y", s.share_y},
                     {"share_z", s.share_z}};
  nlohmann::json modes = nlohmann::json::object();
  for (const auto m : report_modes()) {
    modes[std::string(ais::coordination_mode_name(m))] = {
        {"duration_s", w.modes.duration_s[static_cast<std::size_t>(m)]},
        {"share", w.modes.share(m)}};
  }
  j["modes"] = modes;
  const FollowerCounters& c = w.counters;
  j["follower_counters"] = {{"reports_received", c.reports_received},
                            {"reports_rejected", c.reports_rejected},
                            {"reports_lost", c.reports_lost},
                            {"reports_deadline_missed", c.reports_deadline_missed},
                            {"reports_dds_lost", c.reports_dds_lost},
                            {"own_states_deadline_missed", c.own_states_deadline_missed},
                            {"commands_deadline_missed", c.commands_deadline_missed},
                            {"setpoints_applied", c.setpoints_applied},
                            {"setpoints_refused", c.setpoints_refused},
                            {"setpoints_rejected", c.setpoints_rejected}};
  j["link"] = {{"received", w.link.received},
               {"lost", w.link.lost},
               {"duplicates", w.link.duplicates},
               {"restarts", w.link.restarts},
               {"longest_gap_s", w.link.longest_gap_s},
               {"gaps", w.link.gaps_over},
               {"mean_latency_s", opt_json(w.link.mean_latency_s)},
               {"max_latency_s", opt_json(w.link.max_latency_s)}};
  return j;
}

}  // namespace

std::vector<PlotFigure> render_plots(const Report& rep, const std::string& dir_arg,
                                     PlotFormat format) {
  const fs::path dir = fs::absolute(dir_arg);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw std::runtime_error("cannot create the plot directory " + dir.string() + ": " +
                             ec.message());
  }
  ScriptContext c;
  if (format != PlotFormat::kSvg) c.formats.push_back("png");
  if (format != PlotFormat::kPng) c.formats.push_back("svg");
  c.os << "# Figures of an Alongside run report, written by alongside-report\n"
       << "# (services/report/report_render.cc) with the data files beside it. Redraw or edit:\n"
       << "#   cd " << dir.string() << " && gnuplot report.gp\n"
       << "# Times: s from the report's t0; positions: local NED plane (m), east right, north "
          "up.\n\n"
       << "set encoding utf8\n\n";
  xy_figure(c, rep, dir);
  for (const Run& run : rep.runs) run_figures(c, rep, run, dir);
  if (c.figures.empty()) return {};
  for (PlotFigure& f : c.figures) {
    for (const std::string& ext : c.formats) {
      const fs::path file = dir / (f.stem + "." + ext);
      fs::remove(file, ec);  // a stale file must not pass for a new one
      f.files.push_back(file.string());
    }
  }
  write_file(dir / "report.gp", c.os.str());
  // The script names its files relative to its directory: gnuplot runs there.
  service::run_gnuplot("report.gp", dir);
  for (const PlotFigure& f : c.figures) {
    for (const std::string& file : f.files) {
      if (!fs::is_regular_file(file, ec) || fs::file_size(file, ec) == 0 || ec) {
        throw std::runtime_error("`gnuplot -d report.gp` in " + dir.string() +
                                 " exited with status 0 but " + file + " is missing or empty");
      }
    }
  }
  return c.figures;
}

std::string render_markdown(const Report& rep, const std::vector<PlotFigure>& plots,
                            const std::string& plots_link_dir) {
  std::ostringstream os;
  os << "# Run report: " << (rep.log_path.empty() ? std::string("voyage") : rep.log_path) << "\n\n"
     << "t0 = " << rep.t0_unix_ns << " ns since the Unix epoch (" << rep.t0_source
     << "); times are the samples' source times in s from t0; the last sample at "
     << num(rep.duration_s) << " s.\n\n";
  table_header(os, {"topic", "samples"});
  for (const auto& [topic, n] : rep.samples) table_row(os, {topic, std::to_string(n)});
  os << "\nPhases: approach until |e| = hypot(along, across) stays within "
     << num(rep.options.settle_band_m) << " m"
     << (rep.options.settle_heading_band_rad > 0.0
             ? " and |heading error| within " +
                   num(rep.options.settle_heading_band_rad * kDegPerRad, 1) + " deg"
             : std::string())
     << " for " << num(rep.options.settle_hold_s)
     << " s (from the first status, an applied APPROACH or SET_STATION, or the end of a "
        "break-away); alongside after that; breakaway while the follower is broken away.\n\n";
  if (rep.runs.empty()) os << "**No follower run:** " << rep.no_runs_reason << ".\n\n";
  for (const Run& run : rep.runs) markdown_run(os, rep, run);

  os << "## Link per reporting MMSI (recorder's view)\n\n";
  if (rep.links.empty()) {
    os << "No PositionReport in the log.\n\n";
  } else {
    table_header(
        os,
        {"MMSI", "role", "received", "lost", "duplicates", "restarts", "nominal interval (s)",
         "longest gap (s)", "gaps", "mean latency (s)", "max latency (s)"},
        2);
    for (const MmsiLink& l : rep.links) {
      table_row(os, {std::to_string(l.mmsi), l.role, std::to_string(l.link.received),
                     std::to_string(l.link.lost), std::to_string(l.link.duplicates),
                     std::to_string(l.link.restarts), opt_num(l.nominal_interval_s, 4),
                     num(l.link.longest_gap_s), std::to_string(l.link.gaps_over),
                     opt_num(l.link.mean_latency_s, 4), opt_num(l.link.max_latency_s, 4)});
    }
    os << "\n";
  }
  os << "## Tracks\n\n";
  if (rep.tracks.empty()) {
    os << "No track (no valid position in the log).\n\n";
  } else {
    os << "Local NED plane about " << num(*rep.origin_lat_deg, 6) << " N, "
       << num(*rep.origin_lon_deg, 6) << " E (" << rep.origin_source << ").\n\n";
    table_header(os, {"MMSI", "role", "source", "points"}, 3);
    for (const Track& t : rep.tracks) {
      table_row(os, {std::to_string(t.mmsi), t.role, t.source, std::to_string(t.points.size())});
    }
    os << "\n";
  }
  if (!plots.empty()) {
    os << "## Plots\n\n";
    for (const PlotFigure& f : plots) {
      if (f.files.empty()) continue;
      const std::string name = fs::path(f.files.front()).filename().string();
      const std::string link = plots_link_dir.empty() ? name : plots_link_dir + "/" + name;
      os << "![" << f.title << "](" << link << ")\n\n";
    }
  }
  os << "## Log\n\n";
  if (rep.log_notes.empty() && rep.notes.empty()) {
    os << "The reader and the analysis noted nothing: every sample was used.\n";
  }
  for (const auto& n : rep.log_notes) os << "- reader: " << n << "\n";
  for (const auto& n : rep.notes) os << "- report: " << n << "\n";
  if (!rep.fleet.empty()) {
    os << "\nFleet metadata:\n\n";
    table_header(os, {"key", "value"}, 2);
    for (const auto& [k, v] : rep.fleet) table_row(os, {k, "`" + v + "`"});
  }
  return os.str();
}

std::string render_json(const Report& rep, const std::vector<PlotFigure>& plots) {
  nlohmann::json j;
  j["log"] = rep.log_path;
  j["t0_unix_ns"] = rep.t0_unix_ns;
  j["t0_source"] = rep.t0_source;
  j["duration_s"] = rep.duration_s;
  j["samples"] = rep.samples;
  j["fleet"] = rep.fleet;
  j["origin"] = rep.origin_lat_deg ? nlohmann::json{{"latitude_deg", *rep.origin_lat_deg},
                                                    {"longitude_deg", *rep.origin_lon_deg},
                                                    {"source", rep.origin_source}}
                                   : nlohmann::json(nullptr);
  j["options"] = {{"vessel_mmsi", rep.options.vessel_mmsi ? nlohmann::json(*rep.options.vessel_mmsi)
                                                          : nlohmann::json(nullptr)},
                  {"leader_mmsi", rep.options.leader_mmsi ? nlohmann::json(*rep.options.leader_mmsi)
                                                          : nlohmann::json(nullptr)},
                  {"settle_band_m", rep.options.settle_band_m},
                  {"settle_heading_band_deg", rep.options.settle_heading_band_rad * kDegPerRad},
                  {"settle_hold_s", rep.options.settle_hold_s},
                  {"gap_intervals", rep.options.gap_intervals},
                  {"report_interval_s", opt_json(rep.options.report_interval_s)}};
  j["leader_nominal_interval_s"] = opt_json(rep.leader_nominal_interval_s);
  nlohmann::json runs = nlohmann::json::array();
  for (const Run& run : rep.runs) {
    nlohmann::json r;
    r["number"] = run.number;
    r["vessel_mmsi"] = run.vessel_mmsi;
    r["follower_id"] = run.follower_id;
    r["leader_mmsi"] = run.leader_mmsi;
    r["first_sequence"] = run.first_sequence;
    r["last_sequence"] = run.last_sequence;
    r["scheme"] = ais::scheme_name(run.scheme);
    r["feedback"] = ais::feedback_name(run.feedback);
    r["settling_time_s"] = opt_json(run.settling_time_s);
    r["leader_nominal_interval_s"] = opt_json(run.leader_nominal_interval_s);
    r["whole"] = window_json(run.whole);
    nlohmann::json phases = nlohmann::json::array();
    for (const Phase& p : run.phases) {
      nlohmann::json pj = window_json(p.stats);
      pj["phase"] = phase_name(p.kind);
      pj["number"] = p.number;
      if (p.kind == PhaseKind::kApproach) pj["settling_time_s"] = opt_json(p.settling_time_s);
      phases.push_back(std::move(pj));
    }
    r["phases"] = std::move(phases);
    nlohmann::json by_kind = nlohmann::json::object();
    for (const auto& [kind, stats] : run.by_kind)
      by_kind[std::string(phase_name(kind))] = window_json(stats);
    r["by_phase_kind"] = std::move(by_kind);
    r["notes"] = run.notes;
    runs.push_back(std::move(r));
  }
  j["runs"] = std::move(runs);
  j["no_runs_reason"] =
      rep.no_runs_reason.empty() ? nlohmann::json(nullptr) : nlohmann::json(rep.no_runs_reason);
  nlohmann::json links = nlohmann::json::array();
  for (const MmsiLink& l : rep.links) {
    links.push_back({{"mmsi", l.mmsi},
                     {"role", l.role},
                     {"nominal_interval_s", opt_json(l.nominal_interval_s)},
                     {"received", l.link.received},
                     {"lost", l.link.lost},
                     {"duplicates", l.link.duplicates},
                     {"restarts", l.link.restarts},
                     {"longest_gap_s", l.link.longest_gap_s},
                     {"gaps", l.link.gaps_over},
                     {"mean_latency_s", opt_json(l.link.mean_latency_s)},
                     {"max_latency_s", opt_json(l.link.max_latency_s)}});
  }
  j["links"] = std::move(links);
  nlohmann::json tracks = nlohmann::json::array();
  for (const Track& t : rep.tracks) {
    tracks.push_back(
        {{"mmsi", t.mmsi}, {"role", t.role}, {"source", t.source}, {"points", t.points.size()}});
  }
  j["tracks"] = std::move(tracks);
  nlohmann::json figs = nlohmann::json::array();
  for (const PlotFigure& f : plots) {
    figs.push_back({{"title", f.title}, {"stem", f.stem}, {"files", f.files}});
  }
  j["plots"] = std::move(figs);
  j["log_notes"] = rep.log_notes;
  j["notes"] = rep.notes;
  return j.dump(2) + "\n";
}

}  // namespace alongside::report
