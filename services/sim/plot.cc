// Thesis-style figures of a closed-loop run (Ch. 5), drawn by gnuplot from the CSV of CsvWriter,
// and overlaid figures of several runs (render_overlay_plots, further down).
//
// Notation (NED frame, x = [n, e, psi]^T the follower pose, x_r the pose of the reference
// vehicle, i.e. the point the follower is to hold relative to the leader):
//   synchronization error    x - x_r,  x_dot - x_dot_r             columns err_*, err_*_dot
//   estimation error         e_tilde = e - e_hat, with e = x - x_r  columns e_tilde_*
//   reference-velocity error x_dot_r_hat - x_dot_r                 columns xr_dot_est_err_*
//   thrust                   tau = [X, Y, N]^T in the body frame    columns tau_cmd_*, tau_*
// Time figures have the transient, t0 <= t <= t_steady, in the left column and the run "after
// settling", t >= t_steady, in the right one, autoscaled on its own so that the small
// steady-state errors are visible (as Fig. 5.1 of the thesis).
//
// The figures are produced by one gnuplot script, <out_dir>/plots.gp, which is kept so that it can
// be rerun or edited (`gnuplot plots.gp`, or `gnuplot -e "csv='other.csv'" plots.gp`). Columns
// are addressed by name: the script looks each name up in the CSV header (columnhead()) when it
// runs, so the column order does not matter.

#include "services/sim/plot.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "services/common/gnuplot.h"

namespace alongside::sim {
namespace {

namespace fs = std::filesystem;

// Line types of the script (Okabe-Ito colours, colour-blind safe).
constexpr int kLtNorth = 1;  // n, and surge X
constexpr int kLtEast = 2;   // e, and sway Y
constexpr int kLtYaw = 3;    // psi, and yaw N
constexpr int kLtLeader = 4;
constexpr int kLtReference = 5;
constexpr int kLtFollower = 6;
constexpr int kLtGrid = 9;

constexpr std::array<std::string_view, 2> kFormats = {"png", "svg"};
constexpr int kWidthPx = 1200;

struct Track {
  std::string_view prefix;  // columns <prefix>_n_m and <prefix>_e_m
  std::string_view key;     // legend entry
  int line_type;
  std::string_view style;  // extra gnuplot line options
};

// Drawn in this order: the reference dashed on top of the follower that converges onto it.
constexpr std::array<Track, 3> kTracks = {{
    {"leader", "leader", kLtLeader, ""},
    {"follower", "follower", kLtFollower, ""},
    {"ref", "reference vehicle", kLtReference, " dt (8,4)"},
}};

struct Curve {
  std::string_view column;  // CSV column name
  std::string_view key;     // legend entry (gnuplot enhanced text)
  int line_type;
  bool thin_dashed = false;  // the commanded thrust under the applied one
};

struct Row {
  std::string_view ylabel;  // enhanced text, with units; "\\n" is a line break for gnuplot
  std::vector<Curve> curves;
};

struct TimeFigure {
  std::string_view name;     // file stem
  std::string_view subject;  // appended to the run title
  int height_px;
  std::vector<Row> rows;
};

// Figures 2-4: one row per quantity; each row has a transient and an after-settling panel.
std::vector<TimeFigure> time_figures() {
  return {
      // Figure 2 (as Fig. 5.1 rows 1-2): synchronization errors x - x_r and x_dot - x_dot_r.
      {"errors",
       "synchronization errors",
       800,
       {{"position error x − x_r\\n(m; ψ: rad)",
         {{"err_n_m", "n", kLtNorth}, {"err_e_m", "e", kLtEast}, {"err_psi_rad", "ψ", kLtYaw}}},
        {"velocity error ẋ − ẋ_r\\n(m/s; ψ: rad/s)",
         {{"err_n_dot_m_s", "n", kLtNorth},
          {"err_e_dot_m_s", "e", kLtEast},
          {"err_psi_dot_rad_s", "ψ", kLtYaw}}}}},
      // Figure 3: observer estimation error e_tilde = e - e_hat, and the error of the estimated
      // reference (leader) velocity, x_dot_r_hat - x_dot_r.
      {"estimation",
       "estimation errors",
       800,
       {{"estimation error ẽ = e − ê\\n(m; ψ: rad)",
         {{"e_tilde_n_m", "n", kLtNorth},
          {"e_tilde_e_m", "e", kLtEast},
          {"e_tilde_psi_rad", "ψ", kLtYaw}}},
        {"reference velocity\\nestimate error (m/s; ψ: rad/s)",
         {{"xr_dot_est_err_n_m_s", "n", kLtNorth},
          {"xr_dot_est_err_e_m_s", "e", kLtEast},
          {"xr_dot_est_err_psi_rad_s", "ψ", kLtYaw}}}}},
      // Figure 4: body-frame thrust tau = [X, Y, N]; the commanded thrust thin dashed under the
      // applied one (after saturation) solid, so that saturation shows as the two parting.
      {"thrust",
       "thrust (body frame)",
       900,
       {{"surge force X (N)",
         {{"tau_cmd_x_n", "commanded", kLtNorth, true}, {"tau_x_n", "applied", kLtNorth}}},
        {"sway force Y (N)",
         {{"tau_cmd_y_n", "commanded", kLtEast, true}, {"tau_y_n", "applied", kLtEast}}},
        {"yaw moment N (N m)",
         {{"tau_cmd_n_nm", "commanded", kLtYaw, true}, {"tau_n_nm", "applied", kLtYaw}}}}},
  };
}

// A gnuplot single-quoted string literal holding `s`. Inside single quotes gnuplot interprets
// nothing (no backslash escapes, no `backquote` shell substitution, no @macro expansion) except
// '' for one quote. Control characters (which a single-quoted string cannot hold) become spaces.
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
  out += '\'';
  return out;
}

// A gnuplot floating-point literal (round-trip exact, locale independent; never an integer,
// since gnuplot does integer arithmetic on integer literals).
std::string gp_number(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

// The CSV columns the script uses, each once.
std::vector<std::string> required_columns(const std::vector<TimeFigure>& figures) {
  std::vector<std::string> need = {"t_s", "position_error_m"};
  const auto add = [&need](std::string name) {
    if (std::find(need.begin(), need.end(), name) == need.end()) need.push_back(std::move(name));
  };
  for (const Track& tr : kTracks) {
    add(std::string(tr.prefix) + "_n_m");
    add(std::string(tr.prefix) + "_e_m");
  }
  for (const TimeFigure& fig : figures) {
    for (const Row& row : fig.rows) {
      for (const Curve& c : row.curves) add(std::string(c.column));
    }
  }
  return need;
}

// Checks that the CSV header names every column the figures use, for a clear message before
// gnuplot runs (the script checks it again, for when it is rerun on another file).
void check_csv_header(const fs::path& csv, const std::vector<std::string>& need,
                      std::string_view caller) {
  std::ifstream in(csv);
  std::string header;
  if (!std::getline(in, header)) {
    throw std::runtime_error(std::string(caller) + ": cannot read the header line of " +
                             csv.string());
  }
  std::vector<std::string> have;
  std::istringstream fields(header);
  for (std::string f; std::getline(fields, f, ',');) {
    const auto b = f.find_first_not_of(" \t\r\"");
    const auto e = f.find_last_not_of(" \t\r\"");
    have.push_back(b == std::string::npos ? std::string() : f.substr(b, e - b + 1));
  }
  // Two rows at least, for each window to hold a point (gnuplot stops at an empty plot).
  for (int i = 0; i < 2; ++i) {
    std::string row;
    if (!std::getline(in, row) || row.find_first_not_of(" \t\r") == std::string::npos) {
      throw std::runtime_error(std::string(caller) + ": " + csv.string() +
                               " has fewer than 2 data rows");
    }
  }
  std::string missing;
  for (const std::string& n : need) {
    if (std::find(have.begin(), have.end(), n) == have.end()) {
      missing += (missing.empty() ? "" : ", ") + n;
    }
  }
  if (!missing.empty()) {
    throw std::runtime_error(std::string(caller) + ": " + csv.string() + " lacks the column(s) " +
                             missing);
  }
}

// Opens the `do for` loop over the output formats and selects terminal and output file.
void begin_figure(std::ostream& os, std::string_view name, int height_px) {
  os << "do for [fmt in \"";
  for (const std::string_view f : kFormats) os << (f == kFormats.front() ? "" : " ") << f;
  os << "\"] {\n"
     << "  reset\n"
     << "  set datafile separator \",\"\n"
     << "  set key autotitle columnhead\n"
     << "  if (fmt eq \"png\") {\n"
     << "    set terminal pngcairo size " << kWidthPx << "," << height_px
     << " enhanced font \"DejaVu Sans,11\"\n"
     << "  } else {\n"
     << "    set terminal svg size " << kWidthPx << "," << height_px
     << " dynamic enhanced font \"DejaVu Sans,11\" background rgb \"white\"\n"
     << "  }\n"
     << "  set output outdir.\"/" << name << ".\".fmt\n"
     << "  set grid back lt " << kLtGrid << "\n";
}

void end_figure(std::ostream& os) { os << "  unset output\n}\n\n"; }

// Figure 1: tracks on the chart of the sea, x-axis east, y-axis north, equal scaling.
void emit_xy_figure(std::ostream& os) {
  os << "# ---- Figure 1: tracks of leader, reference vehicle and follower (north up) ----\n";
  begin_figure(os, "xy", 800);
  os << "  set title fig_title.' — tracks' noenhanced font \",13\"\n"
     << "  set size ratio -1  # equal scaling: 1 m east is 1 m north\n"
     << "  set xrange [e_mid - 0.5 * span_e : e_mid + 0.5 * span_e]\n"
     << "  set yrange [n_mid - 0.5 * span_n : n_mid + 0.5 * span_n]\n"
     << "  set xlabel \"east (m)\"\n"
     << "  set ylabel \"north (m)\"\n"
     << "  set key outside right top vertical reverse Left box opaque\n"
     << "  plot \\\n";
  for (const Track& tr : kTracks) {
    os << (&tr == &kTracks.front() ? "    csv" : ", \\\n    ''") << " using c_" << tr.prefix
       << "_e_m:c_" << tr.prefix << "_n_m every stride with lines lt " << tr.line_type << tr.style
       << " title \"" << tr.key << "\"";
  }
  // Start (filled) and end (open circle) points: the first and the last data row of each track.
  for (const bool start : {true, false}) {
    for (const Track& tr : kTracks) {
      os << ", \\\n    '' using c_" << tr.prefix << "_e_m:c_" << tr.prefix << "_n_m every "
         << (start ? "::0::0" : "::i_last::i_last") << " with points lt " << tr.line_type
         << (start ? " pt 7 ps 1.5 " : " pt 6 ps 1.8 lw 2 ")
         << (&tr != &kTracks.front() ? "notitle"
             : start                 ? "title \"start\""
                                     : "title \"end\"");
    }
  }
  os << "\n";
  end_figure(os);
}

// Figures 2-4: one row per quantity, transient left, after settling right.
void emit_time_figure(std::ostream& os, const TimeFigure& fig, int number) {
  os << "# ---- Figure " << number << ": " << fig.subject
     << " (left: transient, right: after settling) ----\n";
  begin_figure(os, fig.name, fig.height_px);
  // Each panel's x range is its window; gnuplot autoscales y to the points inside the x range
  // only. Same left/right margins in every panel so that the columns line up; the legend only in
  // the transient panels (top right, where the transient has decayed); the steady panels share it.
  os << "  set lmargin 13\n"
     << "  set rmargin 3\n"
     << "  set key top right horizontal reverse Left opaque box samplen 2.5 width 1 font \",9\"\n"
     << "  set offsets 0, 0, graph 0.08, graph 0.08\n"
     << "  set format y \"%g\"\n"
     << "  set multiplot layout " << fig.rows.size() << ",2 title fig_title.' — " << fig.subject
     << "' noenhanced font \",13\"\n";
  for (size_t r = 0; r < fig.rows.size(); ++r) {
    const Row& row = fig.rows[r];
    const bool top = r == 0, bottom = r + 1 == fig.rows.size();
    std::string comment(row.ylabel);
    for (auto i = comment.find("\\n"); i != std::string::npos; i = comment.find("\\n", i)) {
      comment.replace(i, 2, " ");
    }
    os << "  # " << comment << "\n"
       << "  set ylabel \"" << row.ylabel << "\"\n"
       << (bottom ? "  set xlabel \"t (s)\"\n" : "  unset xlabel\n");
    for (int w = 0; w < 2; ++w) {
      const std::string lo = w == 0 ? "t0" : "t_steady", hi = w == 0 ? "t_steady" : "t_max";
      os << (w == 0 ? "  set key\n" : "  unset key\n");
      if (top) {
        os << (w == 0 ? "  set title sprintf(\"transient, %g s ≤ t ≤ %g s\", t0, t_steady)\n"
                      : "  set title sprintf(\"after settling, t ≥ %g s\", t_steady)\n");
      } else {
        os << "  unset title\n";
      }
      os << "  set xrange [" << lo << ":" << hi << "]\n"
         << "  plot";
      for (const Curve& c : row.curves) {
        os << (&c == &row.curves.front() ? " csv" : ", \\\n       ''") << " using c_t_s:c_"
           << c.column << " every stride with lines lt " << c.line_type
           << (c.thin_dashed ? " lw 1.2 dt (9,5)" : "") << " title \"" << c.key << "\"";
      }
      os << "\n";
    }
  }
  os << "  unset multiplot\n";
  end_figure(os);
}

// Sets the gnuplot string `columns` to the space-separated names of `columns`.
void emit_column_list(std::ostream& os, const std::vector<std::string>& columns) {
  os << "columns = \"\"\n";
  std::string line;
  for (const std::string& c : columns) {
    if (line.size() + c.size() > 70) {
      os << "columns = columns.\"" << line << "\"\n";
      line.clear();
    }
    line += c + " ";
  }
  os << "columns = columns.\"" << line << "\"\n";
}

// Looks every name of `columns` up in the header of the CSV file held by the gnuplot variable
// `csv_var` and sets <prefix><name> to its column number; exits with status 2 naming the
// column if one is missing (`script_name` prefixes the message).
void emit_column_lookup(std::ostream& os, std::string_view csv_var, std::string_view prefix,
                        std::string_view script_name) {
  os << "stats " << csv_var << " every ::0::0 using (0) nooutput\n"
     << "n_columns = STATS_columns\n"
     << "column_number(name) = sum [i=1:n_columns] (columnhead(i) eq name ? i : 0)\n"
     << "do for [name in columns] {\n"
     << "  stats " << csv_var << " every ::0::0 using (column_number(name)) name \"C\" nooutput\n"
     << "  if (C_max < 1) {\n"
     << "    print sprintf(\"" << script_name << ": %s has no column %s\", " << csv_var
     << ", name)\n"
     << "    exit status 2\n"
     << "  }\n"
     << "  eval sprintf(\"" << prefix << "%s = %d\", name, C_max)\n"
     << "}\n";
}

std::string single_run_script(const fs::path& csv, const fs::path& out_dir,
                              const std::string& title, double steady_from_s,
                              const std::vector<TimeFigure>& figures,
                              const std::vector<std::string>& columns) {
  std::ostringstream os;
  os << "# Thesis-style figures of an Alongside closed-loop run, written by alongside-sim\n"
     << "# (services/sim/plot.cc). Rerun or edit freely; the settings below can be overridden:\n"
     << "#   gnuplot plots.gp\n"
     << "#   gnuplot -e \"csv='other.csv'; outdir='.'; t_steady=200\" plots.gp\n"
     << "# Frame NED: n north, e east, psi heading; x = [n, e, psi], x_r the reference vehicle.\n\n"
     << "if (!exists(\"csv\")) csv = " << gp_string(csv.string()) << "\n"
     << "if (!exists(\"outdir\")) outdir = " << gp_string(out_dir.string()) << "\n"
     << "if (!exists(\"fig_title\")) fig_title = " << gp_string(title) << "\n"
     << "# Start of the steady-state (\"after settling\") window, s.\n"
     << "if (!exists(\"t_steady\")) t_steady = " << gp_number(steady_from_s) << "\n\n"
     << "set encoding utf8\n"
     << "# Okabe-Ito colours; `set linetype` survives the `reset` of each figure.\n"
     << "set linetype " << kLtNorth << " lc rgb \"#0072B2\" lw 1.5 dt solid  # n, surge X\n"
     << "set linetype " << kLtEast << " lc rgb \"#D55E00\" lw 1.5 dt solid  # e, sway Y\n"
     << "set linetype " << kLtYaw << " lc rgb \"#009E73\" lw 1.5 dt solid  # psi, yaw N\n"
     << "set linetype " << kLtLeader << " lc rgb \"#000000\" lw 1.5 dt solid  # leader\n"
     << "set linetype " << kLtReference << " lc rgb \"#009E73\" lw 1.5 dt solid  # reference\n"
     << "set linetype " << kLtFollower << " lc rgb \"#0072B2\" lw 1.5 dt solid  # follower\n"
     << "set linetype " << kLtGrid << " lc rgb \"#e0e0e0\" lw 1 dt solid  # grid\n\n"
     << "set datafile separator \",\"\n"
     << "set key autotitle columnhead\n\n"
     << "# Columns are found by name in the header line, so the column order of the CSV does not\n"
     << "# matter: c_<name> is the number of column <name>. (Numbers, not column(\"<name>\") in\n"
     << "# every `using`, which makes gnuplot look the name up on every row, three times "
        "slower.)\n";
  emit_column_list(os, columns);
  emit_column_lookup(os, "csv", "c_", "plots.gp");
  os << "\n"
     << "# Time span; windows: transient [t0, t_steady], after settling [t_steady, t_max].\n"
     << "# Only rows with a finite position error count (CsvWriter writes nan and inf; stats "
        "drops\n"
     << "# nan as invalid and inf as out of range): a diverged run is plotted up to its last\n"
     << "# finite row, since a window without a single point would stop gnuplot.\n"
     << "stats [*:*] [-1e300:1e300] csv using c_t_s:c_position_error_m name \"T\" nooutput\n"
     << "if (T_invalid + T_outofrange > 0) {\n"
     << "  print sprintf(\"plots.gp: %d rows with a non-finite position error; plotting up to "
        "\".\\\n"
     << "                \"t = %g s\", T_invalid + T_outofrange, T_max_x)\n"
     << "}\n"
     << "# Thin long runs to about 6000 points per curve (smaller SVGs, faster plots).\n"
     << "stride = T_records > 6000 ? int(T_records / 6000) : 1\n"
     << "t0 = T_min_x < 0 ? T_min_x : 0.0\n"
     << "t_max = T_max_x > t0 ? T_max_x : t0 + 1.0\n"
     << "i_last = T_records - 1  # index of the last finite data row (for the end markers)\n"
     << "if (t_steady <= t0 || t_steady >= t_max) {\n"
     << "  print sprintf(\"plots.gp: t_steady = %g s is outside the run (%g s to %g s); \".\\\n"
     << "                \"using the middle\", t_steady, t0, t_max)\n"
     << "  t_steady = t0 + 0.5 * (t_max - t0)\n"
     << "}\n\n"
     << "# Extent of the tracks for the xy figure, widened to the shape of its plot area (width /\n"
     << "# height = xy_aspect): with equal scaling a narrow track would else give a narrow figure\n"
     << "# with unreadable tics.\n"
     << "xy_aspect = 1.2\n"
     << "e_lo = 1e300; e_hi = -1e300; n_lo = 1e300; n_hi = -1e300\n";
  for (const Track& tr : kTracks) {
    os << "stats [-1e300:1e300] [-1e300:1e300] csv using c_" << tr.prefix << "_e_m:c_" << tr.prefix
       << "_n_m name \"P\" nooutput\n"
       << "e_lo = P_min_x < e_lo ? P_min_x : e_lo; e_hi = P_max_x > e_hi ? P_max_x : e_hi\n"
       << "n_lo = P_min_y < n_lo ? P_min_y : n_lo; n_hi = P_max_y > n_hi ? P_max_y : n_hi\n";
  }
  os << "span_e = 1.08 * (e_hi - e_lo); span_n = 1.08 * (n_hi - n_lo)\n"
     << "if (span_e < 1.0 && span_n < 1.0) { span_e = 1.0 }  # a stationary run: 1 m at least\n"
     << "if (span_e < xy_aspect * span_n) { span_e = xy_aspect * span_n }\n"
     << "if (span_n < span_e / xy_aspect) { span_n = span_e / xy_aspect }\n"
     << "e_mid = 0.5 * (e_lo + e_hi); n_mid = 0.5 * (n_lo + n_hi)\n\n";
  emit_xy_figure(os);
  int number = 2;
  for (const TimeFigure& fig : figures) emit_time_figure(os, fig, number++);
  return os.str();
}

// Writes `text` as <out_dir>/<script_name>, runs it and checks that it wrote
// <out_dir>/<stem>.<format> for every stem and format. @return those files.
std::vector<std::string> write_and_run_script(const std::string& out_dir,
                                              const std::string& script_name,
                                              const std::string& text,
                                              const std::vector<std::string>& stems,
                                              std::string_view caller) {
  std::vector<std::string> outputs;
  for (const std::string& stem : stems) {
    for (const std::string_view ext : kFormats) {
      const fs::path file = fs::path(out_dir) / (stem + "." + std::string(ext));
      std::error_code ignored;
      fs::remove(file, ignored);  // so that a stale file cannot pass for a new one
      outputs.push_back(file.string());
    }
  }

  const fs::path script = fs::absolute(out_dir) / script_name;
  {
    std::ofstream out(script);
    out << text;
    out.close();
    if (!out) throw std::runtime_error(std::string(caller) + ": cannot write " + script.string());
  }

  service::run_gnuplot(script);

  for (const std::string& file : outputs) {
    std::error_code ec;
    if (!fs::is_regular_file(file, ec) || fs::file_size(file, ec) == 0 || ec) {
      throw std::runtime_error("`gnuplot -d " + script.string() + "` exited with status 0 but " +
                               file + " is missing or empty");
    }
  }
  return outputs;
}

// ---- Overlaid figures of several runs (render_overlay_plots) ----
//
// Gnuplot variables: csv<k> and label<k> are the CSV file and legend entry of run k (1-based),
// c<k>_<name> the number of column <name> in csv<k>, stride<k> its thinning, T<k>_* its stats.

// Line types of the overlay script: one per run from kLtRun + 1, then leader and reference.
constexpr int kLtRun = 10;
constexpr int kLtOverlayLeader = 4;
constexpr int kLtOverlayReference = 5;
// Okabe-Ito colours for the runs, without black (the leader) and yellow (unreadable on white);
// runs past the sixth repeat them dashed.
constexpr std::array<std::string_view, 6> kRunColours = {"#0072B2", "#D55E00", "#009E73",
                                                         "#CC79A7", "#E69F00", "#56B4E9"};

// One row of an overlaid time figure: the same column of every run.
struct OverlayRow {
  std::string_view ylabel;  // enhanced text, with units; "\\n" is a line break for gnuplot
  std::string_view column;
  bool abs_value = false;  // plot |column|
  bool log_y = false;
};

struct OverlayTimeFigure {
  std::string_view subject;  // appended to the title
  int height_px;
  std::vector<OverlayRow> rows;
};

const OverlayRow kPositionErrorRow = {"position error\\n|p − p_r| (m)", "position_error_m", false,
                                      true};
const OverlayRow kHeadingErrorRow = {"heading error\\n|ψ − ψ_r| (rad)", "heading_error_rad", true,
                                     true};
const OverlayRow kVelocityErrorRow = {"velocity error\\n|ṗ − ṗ_r| (m/s)", "velocity_error_m_s",
                                      false, true};
const OverlayRow kThrustXRow = {"surge force X (N)", "tau_x_n", false, false};
const OverlayRow kThrustYRow = {"sway force Y (N)", "tau_y_n", false, false};
const OverlayRow kThrustNRow = {"yaw moment N (N m)", "tau_n_nm", false, false};

OverlayTimeFigure overlay_time_figure(OverlayFigure f) {
  switch (f) {
    case OverlayFigure::kErrors:
      return {"synchronization errors (log scale)",
              800,
              {kPositionErrorRow, kHeadingErrorRow, kVelocityErrorRow}};
    case OverlayFigure::kThrust:
      return {"applied thrust (body frame)", 800, {kThrustXRow, kThrustYRow, kThrustNRow}};
    case OverlayFigure::kErrorAndThrust:
      return {"position error (log scale) and applied thrust",
              1000,
              {kPositionErrorRow, kThrustXRow, kThrustYRow, kThrustNRow}};
    case OverlayFigure::kTracks:
      break;
  }
  return {"", 0, {}};
}

// The tracks of the xy overlay: (run, column prefix); the leader and reference of run 1.
std::vector<std::pair<size_t, std::string_view>> overlay_tracks(size_t n_runs) {
  std::vector<std::pair<size_t, std::string_view>> tracks = {{1, "leader"}};
  for (size_t k = 1; k <= n_runs; ++k) tracks.emplace_back(k, "follower");
  tracks.emplace_back(1, "ref");
  return tracks;
}

std::vector<std::string> overlay_columns(const std::vector<OverlayOutput>& figures) {
  std::vector<std::string> need = {"t_s", "position_error_m"};
  const auto add = [&need](std::string name) {
    if (std::find(need.begin(), need.end(), name) == need.end()) need.push_back(std::move(name));
  };
  for (const OverlayOutput& f : figures) {
    if (f.figure == OverlayFigure::kTracks) {
      for (const std::string_view prefix : {"leader", "follower", "ref"}) {
        add(std::string(prefix) + "_n_m");
        add(std::string(prefix) + "_e_m");
      }
    } else {
      for (const OverlayRow& row : overlay_time_figure(f.figure).rows) {
        add(std::string(row.column));
      }
    }
  }
  return need;
}

// The line of run k (1-based) and its legend entry, for a `plot` element.
std::string run_style(size_t k) {
  return "with lines lt " + std::to_string(kLtRun + k) + " title label" + std::to_string(k) +
         " noenhanced";
}

void emit_overlay_xy_figure(std::ostream& os, std::string_view stem, size_t n_runs) {
  os << "# ---- " << stem << ": tracks, the follower of every run (north up) ----\n";
  begin_figure(os, stem, 800);
  os << "  set title fig_title.' — tracks' noenhanced font \",13\"\n"
     << "  set size ratio -1  # equal scaling: 1 m east is 1 m north\n"
     << "  set xrange [e_mid - 0.5 * span_e : e_mid + 0.5 * span_e]\n"
     << "  set yrange [n_mid - 0.5 * span_n : n_mid + 0.5 * span_n]\n"
     << "  set xlabel \"east (m)\"\n"
     << "  set ylabel \"north (m)\"\n"
     << "  set key outside right top vertical reverse Left box opaque font \",10\"\n"
     << "  plot \\\n";
  bool first = true;
  for (const auto& [k, prefix] : overlay_tracks(n_runs)) {
    os << (first ? "    " : ", \\\n    ") << "csv" << k << " using c" << k << "_" << prefix
       << "_e_m:c" << k << "_" << prefix << "_n_m every stride" << k << " ";
    if (prefix == "leader") {
      os << "with lines lt " << kLtOverlayLeader << " title 'leader of '.id1 noenhanced";
    } else if (prefix == "ref") {
      os << "with lines lt " << kLtOverlayReference
         << " title 'reference vehicle of '.id1 noenhanced";
    } else {
      os << run_style(k);
    }
    first = false;
  }
  // Start (filled) and end (open circle) of every track.
  for (const bool start : {true, false}) {
    for (const auto& [k, prefix] : overlay_tracks(n_runs)) {
      const int lt = prefix == "leader" ? kLtOverlayLeader
                     : prefix == "ref"  ? kLtOverlayReference
                                        : kLtRun + static_cast<int>(k);
      os << ", \\\n    csv" << k << " using c" << k << "_" << prefix << "_e_m:c" << k << "_"
         << prefix << "_n_m every "
         << (start ? "::0::0" : "::i_last" + std::to_string(k) + "::i_last" + std::to_string(k))
         << " with points lt " << lt << (start ? " pt 7 ps 1.5 " : " pt 6 ps 1.8 lw 2 ")
         << (prefix != "leader" ? "notitle"
             : start            ? "title \"start\""
                                : "title \"end\"");
    }
  }
  os << "\n";
  end_figure(os);
}

void emit_overlay_time_figure(std::ostream& os, std::string_view stem, const OverlayTimeFigure& fig,
                              size_t n_runs) {
  os << "# ---- " << stem << ": " << fig.subject
     << " of every run (left: transient, right: after settling) ----\n";
  begin_figure(os, stem, fig.height_px);
  // As the single-run figures: each panel autoscales y to the points of its own window. One
  // legend, in the top transient panel (its upper right, where the transient has decayed).
  os << "  set lmargin 13\n"
     << "  set rmargin 3\n"
     << "  set key top right vertical reverse Left opaque box samplen 2.5 width 1 font \",9\"\n"
     << "  set offsets 0, 0, graph 0.08, graph 0.08\n"
     << "  set multiplot layout " << fig.rows.size() << ",2 title fig_title.' — " << fig.subject
     << "' noenhanced font \",13\"\n";
  for (size_t r = 0; r < fig.rows.size(); ++r) {
    const OverlayRow& row = fig.rows[r];
    const bool top = r == 0, bottom = r + 1 == fig.rows.size();
    os << "  set ylabel \"" << row.ylabel << "\"\n"
       << (bottom ? "  set xlabel \"t (s)\"\n" : "  unset xlabel\n")
       << (row.log_y ? "  set logscale y\n  set format y \"10^{%L}\"\n"
                     : "  unset logscale y\n  set format y \"%g\"\n");
    for (int w = 0; w < 2; ++w) {
      const std::string lo = w == 0 ? "t0" : "t_steady", hi = w == 0 ? "t_steady" : "t_max";
      os << (top && w == 0 ? "  set key\n" : "  unset key\n");
      if (top) {
        os << (w == 0 ? "  set title sprintf(\"transient, %g s ≤ t ≤ %g s\", t0, t_steady)\n"
                      : "  set title sprintf(\"after settling, t ≥ %g s\", t_steady)\n");
      } else {
        os << "  unset title\n";
      }
      os << "  set xrange [" << lo << ":" << hi << "]\n"
         << "  plot";
      for (size_t k = 1; k <= n_runs; ++k) {
        os << (k == 1 ? " " : ", \\\n       ") << "csv" << k << " using c" << k << "_t_s:";
        if (row.abs_value) {
          os << "(abs(column(c" << k << "_" << row.column << ")))";
        } else {
          os << "c" << k << "_" << row.column;
        }
        os << " every stride" << k << " " << run_style(k);
      }
      os << "\n";
    }
  }
  os << "  unset multiplot\n";
  end_figure(os);
}

std::string overlay_script(const OverlayPlotRequest& request, const std::vector<fs::path>& csvs,
                           const fs::path& out_dir, const std::vector<std::string>& columns) {
  const size_t n = csvs.size();
  const std::string& name = request.script_name;
  std::ostringstream os;
  os << "# Overlaid figures of " << n << " Alongside closed-loop runs, written by alongside-sim\n"
     << "# (services/sim/plot.cc). Rerun or edit freely; the settings below can be overridden:\n"
     << "#   gnuplot " << name << "\n"
     << "#   gnuplot -e \"csv1='a.csv'; label1='a'; outdir='.'; t_steady=200\" " << name << "\n"
     << "# Run k: csv<k>, label<k>; c<k>_<name> is the number of column <name> in csv<k>.\n\n"
     << "if (!exists(\"outdir\")) outdir = " << gp_string(out_dir.string()) << "\n"
     << "if (!exists(\"fig_title\")) fig_title = " << gp_string(request.title) << "\n"
     << "# Start of the steady-state (\"after settling\") window, s.\n"
     << "if (!exists(\"t_steady\")) t_steady = " << gp_number(request.steady_from_s) << "\n";
  for (size_t k = 1; k <= n; ++k) {
    os << "if (!exists(\"csv" << k << "\")) csv" << k << " = " << gp_string(csvs[k - 1].string())
       << "\n"
       << "if (!exists(\"label" << k << "\")) label" << k << " = "
       << gp_string(request.runs[k - 1].label) << "\n";
    if (k == 1) {
      const OverlayRun& r = request.runs.front();
      os << "if (!exists(\"id1\")) id1 = " << gp_string(r.id.empty() ? r.label : r.id) << "\n";
    }
  }
  os << "\nset encoding utf8\n"
     << "# Okabe-Ito colours, one per run; `set linetype` survives the `reset` of each figure.\n"
     << "set linetype " << kLtOverlayLeader << " lc rgb \"#000000\" lw 1.5 dt solid  # leader\n"
     << "set linetype " << kLtOverlayReference
     << " lc rgb \"#808080\" lw 1.5 dt (8,4)  # reference vehicle\n"
     << "set linetype " << kLtGrid << " lc rgb \"#e0e0e0\" lw 1 dt solid  # grid\n";
  for (size_t k = 1; k <= n; ++k) {
    os << "set linetype " << kLtRun + k << " lc rgb \"" << kRunColours[(k - 1) % kRunColours.size()]
       << "\" lw 1.5 dt " << (k <= kRunColours.size() ? "solid" : "(6,3)") << "  # run " << k
       << "\n";
  }
  os << "\nset datafile separator \",\"\n"
     << "set key autotitle columnhead\n\n"
     << "# Columns are found by name in each header line (the column order does not matter).\n";
  emit_column_list(os, columns);
  for (size_t k = 1; k <= n; ++k) {
    const std::string kk = std::to_string(k);
    emit_column_lookup(os, "csv" + kk, "c" + kk + "_", name);
  }
  os << "\n# Time span of each run, counting only rows with a finite position error (a diverged\n"
     << "# run is plotted up to its last finite row); thinning to about 6000 points per curve.\n"
     << "t0 = 0.0\n"
     << "t_max = -1e300\n";
  for (size_t k = 1; k <= n; ++k) {
    const std::string kk = std::to_string(k);
    os << "stats [*:*] [-1e300:1e300] csv" << kk << " using c" << kk << "_t_s:c" << kk
       << "_position_error_m name \"T" << kk << "\" nooutput\n"
       << "if (T" << kk << "_invalid + T" << kk << "_outofrange > 0) {\n"
       << "  print sprintf(\"" << name << ": %s: %d rows with a non-finite position error; \".\\\n"
       << "                \"plotting up to t = %g s\", csv" << kk << ", T" << kk << "_invalid + T"
       << kk << "_outofrange, T" << kk << "_max_x)\n"
       << "}\n"
       << "stride" << kk << " = T" << kk << "_records > 6000 ? int(T" << kk
       << "_records / 6000) : 1\n"
       << "i_last" << kk << " = T" << kk << "_records - 1\n"
       << "t0 = T" << kk << "_min_x < t0 ? T" << kk << "_min_x : t0\n"
       << "t_max = T" << kk << "_max_x > t_max ? T" << kk << "_max_x : t_max\n";
  }
  os << "t_max = t_max > t0 ? t_max : t0 + 1.0\n"
     << "if (t_steady <= t0 || t_steady >= t_max) {\n"
     << "  print sprintf(\"" << name
     << ": t_steady = %g s is outside the runs (%g s to %g s); \".\\\n"
     << "                \"using the middle\", t_steady, t0, t_max)\n"
     << "  t_steady = t0 + 0.5 * (t_max - t0)\n"
     << "}\n\n";
  const bool tracks =
      std::any_of(request.figures.begin(), request.figures.end(),
                  [](const OverlayOutput& f) { return f.figure == OverlayFigure::kTracks; });
  if (tracks) {
    os << "# Extent of the tracks, widened to the shape of the plot area (width / height =\n"
       << "# xy_aspect), as in plots.gp of a single run.\n"
       << "xy_aspect = 1.2\n"
       << "e_lo = 1e300; e_hi = -1e300; n_lo = 1e300; n_hi = -1e300\n";
    for (const auto& [k, prefix] : overlay_tracks(n)) {
      os << "stats [-1e300:1e300] [-1e300:1e300] csv" << k << " using c" << k << "_" << prefix
         << "_e_m:c" << k << "_" << prefix << "_n_m name \"P\" nooutput\n"
         << "e_lo = P_min_x < e_lo ? P_min_x : e_lo; e_hi = P_max_x > e_hi ? P_max_x : e_hi\n"
         << "n_lo = P_min_y < n_lo ? P_min_y : n_lo; n_hi = P_max_y > n_hi ? P_max_y : n_hi\n";
    }
    os << "span_e = 1.08 * (e_hi - e_lo); span_n = 1.08 * (n_hi - n_lo)\n"
       << "if (span_e < 1.0 && span_n < 1.0) { span_e = 1.0 }  # a stationary run: 1 m at least\n"
       << "if (span_e < xy_aspect * span_n) { span_e = xy_aspect * span_n }\n"
       << "if (span_n < span_e / xy_aspect) { span_n = span_e / xy_aspect }\n"
       << "e_mid = 0.5 * (e_lo + e_hi); n_mid = 0.5 * (n_lo + n_hi)\n\n";
  }
  for (const OverlayOutput& f : request.figures) {
    if (f.figure == OverlayFigure::kTracks) {
      emit_overlay_xy_figure(os, f.stem, n);
    } else {
      emit_overlay_time_figure(os, f.stem, overlay_time_figure(f.figure), n);
    }
  }
  return os.str();
}

}  // namespace

std::vector<std::string> render_plots(const std::string& csv_path, const std::string& out_dir,
                                      const std::string& title, double steady_from_s) {
  if (!std::isfinite(steady_from_s)) {
    throw std::runtime_error("render_plots: steady_from_s is not finite");
  }
  const fs::path csv = fs::absolute(csv_path);
  if (!fs::is_regular_file(csv)) {
    throw std::runtime_error("render_plots: no CSV file " + csv.string());
  }
  const std::vector<TimeFigure> figures = time_figures();
  const std::vector<std::string> columns = required_columns(figures);
  check_csv_header(csv, columns, "render_plots");
  fs::create_directories(out_dir);
  const fs::path dir = fs::absolute(out_dir);

  std::vector<std::string> stems = {"xy"};
  for (const TimeFigure& fig : figures) stems.emplace_back(fig.name);
  return write_and_run_script(out_dir, "plots.gp",
                              single_run_script(csv, dir, title, steady_from_s, figures, columns),
                              stems, "render_plots");
}

std::vector<std::string> run_gnuplot_script(const std::string& out_dir,
                                            const std::string& script_name,
                                            const std::string& script,
                                            const std::vector<std::string>& stems) {
  if (script_name.empty() || script_name.find('/') != std::string::npos) {
    throw std::runtime_error("run_gnuplot_script: script_name must be a plain file name");
  }
  fs::create_directories(out_dir);
  return write_and_run_script(out_dir, script_name, script, stems, "run_gnuplot_script");
}

std::vector<std::string> render_overlay_plots(const OverlayPlotRequest& request) {
  if (request.runs.empty()) throw std::runtime_error("render_overlay_plots: no runs");
  if (request.figures.empty()) throw std::runtime_error("render_overlay_plots: no figures");
  if (!std::isfinite(request.steady_from_s)) {
    throw std::runtime_error("render_overlay_plots: steady_from_s is not finite");
  }
  if (request.script_name.empty() || request.script_name.find('/') != std::string::npos) {
    throw std::runtime_error("render_overlay_plots: script_name must be a plain file name");
  }
  const std::vector<std::string> columns = overlay_columns(request.figures);
  std::vector<fs::path> csvs;
  for (const OverlayRun& run : request.runs) {
    const fs::path csv = fs::absolute(run.csv_path);
    if (!fs::is_regular_file(csv)) {
      throw std::runtime_error("render_overlay_plots: no CSV file " + csv.string());
    }
    check_csv_header(csv, columns, "render_overlay_plots");
    csvs.push_back(csv);
  }
  fs::create_directories(request.out_dir);
  const fs::path dir = fs::absolute(request.out_dir);

  std::vector<std::string> stems;
  for (const OverlayOutput& f : request.figures) {
    const bool plain = !f.stem.empty() && std::all_of(f.stem.begin(), f.stem.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
    });
    if (!plain) {
      throw std::runtime_error("render_overlay_plots: file stem '" + f.stem +
                               "' is not made of letters, digits, '_', '-' and '.'");
    }
    stems.push_back(f.stem);
  }
  return write_and_run_script(request.out_dir, request.script_name,
                              overlay_script(request, csvs, dir, columns), stems,
                              "render_overlay_plots");
}

}  // namespace alongside::sim
