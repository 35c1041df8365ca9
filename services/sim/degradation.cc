// alongside-sim --study degradation (study.h): steady-state error against loss rate and report
// period for each scenario (scheme), several seeds per point.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/sim/studies.h"
#include "services/sim/plot.h"
#include "services/sim/study.h"

namespace alongside::sim::cli {
namespace {

namespace fs = std::filesystem;

// Station-keeping limits of the headlines (steady max position error, m): a metre, and a tenth
// of one (7 m at the 1:70 scale of Cybership II, whose station is 1 m abeam in t3.3).
constexpr double kStationM = 1.0;
constexpr double kStationLimitsM[] = {kStationM, 0.1};

struct RunResult {
  std::uint64_t seed = 0;
  Summary summary;
};

// One point of a sweep on one scenario: its runs, one per seed.
struct PointRuns {
  const DegradationPoint* point = nullptr;
  size_t scenario = 0;
  std::vector<RunResult> runs;
};

// Median, min and max of a sample (non-finite runs count as +inf).
struct Spread {
  double median = 0.0, min = 0.0, max = 0.0;
};
Spread spread(std::vector<double> v) {
  if (v.empty()) return {std::nan(""), std::nan(""), std::nan("")};
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  const double median = n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return {median, v.front(), v.back()};
}

double rms_of(const Summary& s) {
  return s.finite ? s.rms_position_error_m : std::numeric_limits<double>::infinity();
}
double max_of(const Summary& s) {
  return s.finite ? s.max_position_error_m : std::numeric_limits<double>::infinity();
}

Spread rms_spread(const PointRuns& p) {
  std::vector<double> v;
  for (const RunResult& r : p.runs) v.push_back(rms_of(r.summary));
  return spread(v);
}
Spread max_spread(const PointRuns& p) {
  std::vector<double> v;
  for (const RunResult& r : p.runs) v.push_back(max_of(r.summary));
  return spread(v);
}

std::string cell(const Spread& s) {
  if (!std::isfinite(s.median)) return "diverged";
  if (s.max - s.min <= 1e-3 * std::abs(s.median)) return format_number(s.median);
  return format_number(s.median) + " (" + format_number(s.min) + "–" +
         (std::isfinite(s.max) ? format_number(s.max) : std::string("diverged")) + ")";
}

// A gnuplot-readable number ("nan" for a point it must skip).
std::string csv_number(double v) {
  if (!std::isfinite(v)) return "nan";
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string x_text(const std::string& sweep, double x) {
  return sweep == "report_period" ? format_number(x) + " s"
                                  : format_number(std::round(x * 100.0)) + " %";
}

const char* sweep_title(const std::string& sweep) {
  if (sweep == "bernoulli") return "Loss rate, independent (Bernoulli) losses, 10 Hz reports";
  if (sweep == "gilbert_elliott") return "Loss rate, bursts of 1 s mean (Gilbert), 10 Hz reports";
  return "Report period, lossless";
}

// The gnuplot script of the figure: steady RMS (top) and max (bottom) position error against
// loss rate (left, Bernoulli solid, bursts dashed) and report period (right), log scales.
std::string figure_script(const fs::path& dir, const std::vector<std::string>& labels,
                          const std::vector<std::string>& legends, const std::string& stem) {
  std::ostringstream gp;
  gp << "# alongside-sim --study degradation. Rerun in this folder with\n"
     << "#   gnuplot -e \"outdir='.'\" " << stem << ".gp\n"
     << "if (!exists(\"outdir\")) outdir = '" << dir.string() << "'\n"
     << "do for [fmt in \"png svg\"] {\n"
     << "  reset\n"
     << "  set datafile separator \",\"\n"
     << "  if (fmt eq \"png\") {\n"
     << "    set terminal pngcairo size 1200,900 enhanced font \"DejaVu Sans,11\"\n"
     << "  } else {\n"
     << "    set terminal svg size 1200,900 dynamic enhanced font \"DejaVu Sans,11\" "
        "background rgb \"white\"\n"
     << "  }\n"
     << "  set output outdir.\"/" << stem << ".\".fmt\n"
     << "  set linetype 1 lc rgb \"#0072B2\" lw 2 pt 7\n"
     << "  set linetype 2 lc rgb \"#D55E00\" lw 2 pt 5\n"
     << "  set linetype 3 lc rgb \"#009E73\" lw 2 pt 9\n"
     << "  set linetype 4 lc rgb \"#CC79A7\" lw 2 pt 11\n"
     << "  set linetype 5 lc rgb \"#56B4E9\" lw 2 pt 13\n"
     << "  set linetype 6 lc rgb \"#E69F00\" lw 2 pt 15\n"
     << "  set grid\n"
     << "  set logscale y\n"
     << "  set format y \"10^{%T}\"\n"
     << "  set multiplot layout 2,2 title \"Degradation: steady-state position error, median "
        "and min-max over the seeds\"\n";
  const char* ylabel[2] = {"steady RMS |p − p_r| (m)", "steady max |p − p_r| (m)"};
  const int col[2] = {2, 5};  // median columns; min, max follow
  for (int row = 0; row < 2; ++row) {
    // Loss rate.
    gp << "  unset key\n"
       << "  unset logscale x\n"
       << "  set xlabel \"leader reports lost (%), 10 Hz (solid: independent, dashed: 1 s "
          "bursts)\"\n"
       << "  set ylabel \"" << ylabel[row] << "\"\n"
       << "  plot ";
    for (size_t i = 0; i < labels.size(); ++i) {
      const int lt = static_cast<int>(i % 6) + 1;
      for (const char* sweep : {"bernoulli", "gilbert_elliott"}) {
        const bool dashed = sweep[0] == 'g';
        gp << (i == 0 && !dashed ? "" : ", \\\n       ") << "outdir.'/csv/" << sweep << "_"
           << labels[i] << ".csv' using ($1*100):" << col[row] << ":" << col[row] + 1 << ":"
           << col[row] + 2 << " with yerrorlines lt " << lt << (dashed ? " dt 2" : "") << " title '"
           << (dashed ? legends[i] + ", bursts" : legends[i]) << "'";
      }
    }
    gp << "\n";
    // Report period.
    gp << (row == 0 ? "  set key top left font \",9\" noenhanced\n" : "") << "  set logscale x\n"
       << "  set xlabel \"report period (s), lossless\"\n"
       << "  set ylabel \"" << ylabel[row] << "\"\n";
    if (row == 1)
      gp << "  set arrow 1 from graph 0, first " << kStationM << " to graph 1, first " << kStationM
         << " nohead dt 3 lc rgb \"black\"\n";
    gp << "  plot ";
    for (size_t i = 0; i < labels.size(); ++i) {
      const int lt = static_cast<int>(i % 6) + 1;
      gp << (i == 0 ? "" : ", \\\n       ") << "outdir.'/csv/report_period_" << labels[i]
         << ".csv' using 1:" << col[row] << ":" << col[row] + 1 << ":" << col[row] + 2
         << " with yerrorlines lt " << lt << " title '" << legends[i] << "'";
    }
    gp << "\n  unset arrow 1\n";
  }
  gp << "  unset multiplot\n  unset output\n}\n";
  return gp.str();
}

}  // namespace

std::vector<std::string> default_degradation_scenarios() { return {"t5.1", "t5.2", "t3.3"}; }

int run_degradation_study(const std::vector<std::string>& scenarios, int seeds,
                          const BatchOptions& options, std::ostream& out) {
  if (scenarios.empty() || options.out_dir.empty() || seeds < 1) {
    spdlog::error("--study degradation needs scenarios, --out DIR and at least one seed");
    return kBadInput;
  }
  const std::vector<DegradationPoint> points = degradation_points();
  // Load everything first: a bad scenario or override fails before any run.
  std::vector<PointRuns> grid;
  std::vector<std::vector<PreparedRun>> prepared;  // [point * scenarios + scenario][seed]
  std::vector<std::string> labels, legends;
  try {
    std::vector<PreparedRun> firsts;
    for (const std::string& s : scenarios) firsts.push_back(prepare_run(s, options.overrides));
    assign_labels(firsts);
    for (const PreparedRun& r : firsts) {
      labels.push_back(r.label);
      legends.push_back(r.label + " " + scheme_name(r.setup.scheme) + ", " +
                        feedback_name(r.setup.feedback));
    }
    for (const DegradationPoint& p : points) {
      for (size_t i = 0; i < scenarios.size(); ++i) {
        grid.push_back({&p, i, {}});
        std::vector<PreparedRun> per_seed;
        for (int seed = 1; seed <= seeds; ++seed) {
          std::vector<std::string> o = p.study_case.overrides;
          o.push_back("seed=" + std::to_string(seed));
          o.insert(o.end(), options.overrides.begin(), options.overrides.end());
          per_seed.push_back(prepare_run(scenarios[i], o));
        }
        prepared.push_back(std::move(per_seed));
      }
    }
    create_output_dir(options.out_dir);
    create_output_dir((fs::path(options.out_dir) / "csv").string());
  } catch (const BatchError& e) {
    spdlog::error("{}", e.what());
    return e.code();
  }

  const size_t total = grid.size() * static_cast<size_t>(seeds);
  spdlog::info("study=degradation points={} scenarios={} seeds={} runs={}", points.size(),
               scenarios.size(), seeds, total);
  bool interrupted = false;
  size_t done_runs = 0;
  std::vector<RunRecord> records;
  for (size_t g = 0; g < grid.size() && !interrupted; ++g) {
    for (const PreparedRun& run : prepared[g]) {
      if (options.stop_requested && options.stop_requested()) {
        spdlog::warn("interrupted after {} of {} runs; writing the points done", done_runs, total);
        interrupted = true;
        break;
      }
      RunOptions ro;
      ro.steady_from_s = options.steady_from_s;
      ro.should_stop = options.abort_run;
      Summary s;
      try {
        s = sim::run(run.setup, ro);
      } catch (const std::invalid_argument& e) {
        spdlog::error("scenario {} cannot run: {}", run.scenario_arg, e.what());
        return kBadInput;
      }
      ++done_runs;
      if (s.stopped_early) interrupted = true;
      records.push_back({run, s, {}, 0});
      grid[g].runs.push_back({run.setup.seed, s});
    }
    if (!interrupted) {
      const Spread rms = rms_spread(grid[g]);
      spdlog::info("study=degradation case={} scenario={} rms_median_m={:.4g} max_median_m={:.4g}",
                   grid[g].point->study_case.name, labels[grid[g].scenario], rms.median,
                   max_spread(grid[g]).median);
    }
  }
  // Points with every seed run.
  std::vector<const PointRuns*> complete;
  for (const PointRuns& p : grid) {
    if (p.runs.size() == static_cast<size_t>(seeds)) complete.push_back(&p);
  }

  const fs::path dir(options.out_dir);
  bool output_failed = false;
  try {
    // Every run.
    std::ostringstream all;
    all << "sweep,x,case,scenario,scheme,feedback,seed,finite,rms_position_error_m,"
           "max_position_error_m,max_heading_error_rad,reports_sent,reports_lost,"
           "reports_accepted\n";
    for (const PointRuns& p : grid) {
      for (const RunResult& r : p.runs) {
        const Summary& s = r.summary;
        all << p.point->sweep << "," << csv_number(p.point->x) << "," << p.point->study_case.name
            << "," << labels[p.scenario] << "," << s.scheme << "," << s.feedback << "," << r.seed
            << "," << (s.finite ? 1 : 0) << "," << csv_number(s.rms_position_error_m) << ","
            << csv_number(s.max_position_error_m) << "," << csv_number(s.max_heading_error_rad)
            << "," << (s.link ? s.link->sent : 0) << "," << (s.link ? s.link->lost : 0) << ","
            << (s.link ? s.link->accepted : 0) << "\n";
      }
    }
    write_text_file((dir / "degradation.csv").string(), all.str());
    // One curve per sweep and scenario (what the figure draws).
    std::map<std::string, std::ostringstream> curves;
    for (const PointRuns* p : complete) {
      const std::string key = p->point->sweep + "_" + labels[p->scenario];
      std::ostringstream& c = curves[key];
      if (c.tellp() == 0) {
        c << "x,rms_median_m,rms_min_m,rms_max_m,max_median_m,max_min_m,max_max_m\n";
      }
      const Spread r = rms_spread(*p), m = max_spread(*p);
      c << csv_number(p->point->x) << "," << csv_number(r.median) << "," << csv_number(r.min) << ","
        << csv_number(r.max) << "," << csv_number(m.median) << "," << csv_number(m.min) << ","
        << csv_number(m.max) << "\n";
    }
    for (const auto& [key, text] : curves) {
      write_text_file((dir / "csv" / (key + ".csv")).string(), text.str());
    }
  } catch (const BatchError& e) {
    spdlog::error("{}", e.what());
    output_failed = true;
  }

  // The tables: one per sweep, rows = swept value, per scenario steady RMS and max.
  std::ostringstream md;
  md << "# Study degradation: " <<
      [&] {
        std::string t;
        for (const std::string& l : legends) t += (t.empty() ? "" : " vs ") + l;
        return t;
      }()
     << "\n\n"
     << "Steady-state position error |p − p_r| (m, over t ≥ "
     << format_number(
            options.steady_from_s.value_or(0.5 * prepared.front().front().setup.duration_s))
     << " s) behind the link model (`link` in the scenario): 50 Hz own fixes, dead reckoning "
        "between samples (EXTRAPOLATE). Median over "
     << seeds << " seeds (1.." << seeds
     << "), min–max in brackets where they differ. Overrides on every run: "
     << (options.overrides.empty() ? "none"
                                   : "`" +
                                         [&] {
                                           std::string t;
                                           for (const std::string& o : options.overrides)
                                             t += (t.empty() ? "" : "`, `") + o;
                                           return t;
                                         }() +
                                         "`")
     << ".\n";
  std::string table_text;
  for (const char* sweep : {"bernoulli", "gilbert_elliott", "report_period"}) {
    std::vector<std::string> header = {sweep == std::string("report_period") ? "period" : "lost"};
    for (const std::string& l : labels) {
      header.push_back(l + " RMS (m)");
      header.push_back(l + " max (m)");
    }
    std::vector<std::vector<std::string>> rows;
    std::map<double, std::vector<std::string>> by_x;
    for (const PointRuns* p : complete) {
      if (p->point->sweep != sweep) continue;
      std::vector<std::string>& row = by_x[p->point->x];
      if (row.empty()) {
        row.assign(1 + 2 * labels.size(), "not run");
        row[0] = x_text(sweep, p->point->x);
      }
      row[1 + 2 * p->scenario] = cell(rms_spread(*p));
      row[2 + 2 * p->scenario] = cell(max_spread(*p));
    }
    for (auto& [x, row] : by_x) rows.push_back(row);
    if (rows.empty()) continue;
    const std::string t = markdown_table(header, rows);
    table_text += std::string("## ") + sweep_title(sweep) + "\n\n" + t + "\n";
  }
  md << "\n" << table_text;

  // Headlines: RMS growth at 30 % independent loss; the longest period holding within 1 m.
  std::ostringstream head;
  head << "## Headlines\n\n";
  for (size_t i = 0; i < labels.size(); ++i) {
    const auto find = [&](const std::string& sweep, double x) -> const PointRuns* {
      for (const PointRuns* p : complete) {
        if (p->scenario == i && p->point->sweep == sweep && std::abs(p->point->x - x) < 1e-9) {
          return p;
        }
      }
      return nullptr;
    };
    head << "- **" << legends[i] << "**:";
    const PointRuns* base = find("bernoulli", 0.0);
    for (const char* sweep : {"bernoulli", "gilbert_elliott"}) {
      const PointRuns* p30 = find(sweep, 0.3);
      if (base && p30) {
        const double b = rms_spread(*base).median, l = rms_spread(*p30).median;
        head << " 30 % " << (sweep[0] == 'b' ? "independent" : "bursty") << " loss: RMS "
             << format_number(b) << " → " << format_number(l) << " m (" << (l >= b ? "+" : "")
             << format_number(100.0 * (l / b - 1.0)) << " %);";
      }
    }
    for (const double limit_m : kStationLimitsM) {
      // The longest period before the first one where some seed's steady max reaches the limit.
      double holds_to = -1.0, fails_at = -1.0;
      for (const PointRuns* p : complete) {
        if (p->scenario != i || p->point->sweep != "report_period" || fails_at > 0) continue;
        if (max_spread(*p).max < limit_m) {
          holds_to = p->point->x;
        } else {
          fails_at = p->point->x;
        }
      }
      head << " within " << format_number(limit_m) << " m (steady max, every seed): ";
      if (fails_at < 0) {
        head << "at every report period swept (to " << format_number(holds_to) << " s);";
      } else if (holds_to > 0) {
        head << "up to a report period of " << format_number(holds_to) << " s, not at "
             << format_number(fails_at) << " s;";
      } else {
        head << "not even at " << format_number(fails_at) << " s;";
      }
    }
    long diverged = 0, runs = 0;
    for (const PointRuns* p : complete) {
      if (p->scenario != i) continue;
      for (const RunResult& r : p->runs) {
        ++runs;
        if (!r.summary.finite) ++diverged;
      }
    }
    head << " " << diverged << " of " << runs << " runs diverged (non-finite)";
    if (diverged > 0) {
      std::string where;
      for (const PointRuns* p : complete) {
        if (p->scenario != i) continue;
        if (std::any_of(p->runs.begin(), p->runs.end(),
                        [](const RunResult& r) { return !r.summary.finite; })) {
          where += (where.empty() ? "" : ", ") + p->point->study_case.name;
        }
      }
      head << ": " << where;
    }
    head << "\n";
  }
  md << "\n" << head.str();
  md << "\nEvery run: `degradation.csv`; the curves: `csv/<sweep>_<scenario>.csv`; the figure: "
        "`degradation.png` / `.svg` (script `degradation.gp`).\n";
  out << table_text << "\n" << head.str() << std::flush;
  try {
    write_text_file((dir / "degradation.md").string(), md.str());
    spdlog::info("table written: {}", (dir / "degradation.md").string());
  } catch (const BatchError& e) {
    spdlog::error("{}", e.what());
    output_failed = true;
  }

  if (!interrupted && !output_failed) {
    try {
      for (const auto& f : run_gnuplot_script(
               options.out_dir, "degradation.gp",
               figure_script(fs::absolute(dir), labels, legends, "degradation"), {"degradation"})) {
        spdlog::info("plot written: {}", f);
      }
    } catch (const std::exception& e) {
      const bool any_non_finite = std::any_of(records.begin(), records.end(),
                                              [](const RunRecord& r) { return !r.summary.finite; });
      const ExitCode code = plot_failure(e, options, any_non_finite, "the degradation figure");
      if (code == kInterrupted) interrupted = true;
      if (code == kOutputError) output_failed = true;
    }
  }
  return batch_exit_code(records, interrupted, output_failed);
}

}  // namespace alongside::sim::cli
