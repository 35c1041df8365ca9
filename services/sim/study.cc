#include "services/sim/study.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "common/sim/studies.h"
#include "services/sim/plot.h"

namespace alongside::sim::cli {
namespace {

namespace fs = std::filesystem;

// Rows per CSV of a study (every k-th control step): what the figures draw (plot.cc thins to
// about 6000 points per curve too); the table is computed from every step.
constexpr long kStudyCsvRows = 6000;

struct CaseRuns {
  StudyCase study_case;
  std::vector<PreparedRun> runs;                  // one per scenario, in --study-scenarios order
  std::vector<std::optional<RunRecord>> records;  // empty: not run (interrupted)
};

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : sep) + s;
  return out;
}

// "2.99×": how many times smaller, 3 significant digits.
std::string ratio_text(double r) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g×", r);
  return buf;
}

// "t5.1 (observer_controller)": a scenario and its scheme, as the per-case lines name them.
std::string scheme_label(const PreparedRun& r) {
  return r.label + " (" + scheme_name(r.setup.scheme) + ")";
}

std::string study_table(const std::vector<CaseRuns>& cases,
                        const std::vector<std::string>& labels) {
  std::vector<std::string> header = {"case"};
  for (const std::string& l : labels) {
    for (const char* col : {"max pos (m)", "RMS pos (m)", "max heading (rad)", "max vel (m/s)",
                            "settling (s)", "saturated", "energy (J)"}) {
      header.push_back(l + " " + col);
    }
  }
  std::vector<std::vector<std::string>> rows;
  for (const CaseRuns& c : cases) {
    std::vector<std::string> row = {c.study_case.name};
    for (const std::optional<RunRecord>& r : c.records) {
      if (!r) {
        row.insert(row.end(), 7, "not run");
        continue;
      }
      const Summary& s = r->summary;
      const std::string flag = !s.finite ? " (failed)" : s.stopped_early ? " (cut)" : "";
      row.push_back(format_number(s.max_position_error_m) + flag);
      row.push_back(format_number(s.rms_position_error_m));
      row.push_back(format_number(s.max_heading_error_rad));
      row.push_back(format_number(s.max_velocity_error_m_s));
      row.push_back(format_settling(s.settling_time_s));
      row.push_back(format_fraction(s.saturated_fraction));
      row.push_back(format_number(s.thrust_energy_j));
    }
    rows.push_back(std::move(row));
  }
  return markdown_table(header, rows);
}

// One line per case: which scenario (scheme) had the smaller steady max position error.
std::string verdict(const CaseRuns& c) {
  struct Entry {
    std::string who;
    double max_m, rms_m;
  };
  std::vector<Entry> ok;
  std::vector<std::string> bad;
  for (size_t i = 0; i < c.runs.size(); ++i) {
    const std::optional<RunRecord>& r = c.records[i];
    const std::string who = scheme_label(c.runs[i]);
    if (!r) {
      bad.push_back(who + " not run (interrupted)");
    } else if (!r->summary.finite) {
      bad.push_back(who + " failed (" + failure_text(r->summary) + ")");
    } else if (r->summary.stopped_early) {
      bad.push_back(who + " was cut short at t=" + format_number(r->summary.duration_s) + " s");
    } else {
      ok.push_back({who, r->summary.max_position_error_m, r->summary.rms_position_error_m});
    }
  }
  std::stable_sort(ok.begin(), ok.end(),
                   [](const Entry& a, const Entry& b) { return a.max_m < b.max_m; });
  std::ostringstream os;
  os << "- **" << c.study_case.name << "**: ";
  if (ok.empty()) {
    os << "no comparable run";
  } else if (ok.size() == 1) {
    os << ok[0].who << ": steady max position error " << format_number(ok[0].max_m) << " m (RMS "
       << format_number(ok[0].rms_m) << " m)";
  } else if (ok[1].max_m <= ok[0].max_m * 1.01) {
    os << "about equal steady max position error, " << ok[0].who << " "
       << format_number(ok[0].max_m) << " m and " << ok[1].who << " " << format_number(ok[1].max_m)
       << " m";
  } else {
    os << ok[0].who << " had the smaller steady max position error: " << format_number(ok[0].max_m)
       << " m vs " << format_number(ok[1].max_m) << " m for " << ok[1].who << " ("
       << ratio_text(ok[1].max_m / ok[0].max_m) << " smaller); RMS " << format_number(ok[0].rms_m)
       << " m vs " << format_number(ok[1].rms_m) << " m";
    if (ok[1].rms_m < ok[0].rms_m) os << " (the RMS favours " << ok[1].who << ")";
    for (size_t i = 2; i < ok.size(); ++i) {
      os << "; " << ok[i].who << " " << format_number(ok[i].max_m) << " m";
    }
  }
  if (!bad.empty()) os << "; " << join(bad, "; ");
  os << "\n";
  return os.str();
}

std::string study_markdown(const std::string& name, const std::vector<CaseRuns>& cases,
                           const std::vector<std::string>& labels, const BatchOptions& options,
                           const std::string& table, const std::string& verdicts, bool figures,
                           long csv_every_max) {
  std::ostringstream md;
  md << "# Study " << name << ": " << join(labels, " vs ") << "\n\n";
  // The scenarios as the first case ran them (the cases change disturbances, not rates).
  for (const PreparedRun& r : cases.front().runs) {
    const SimulationSetup& s = r.setup;
    md << "- " << r.label << (r.scenario_arg == r.label ? "" : " (" + r.scenario_arg + ")") << ": "
       << scheme_name(s.scheme) << ", " << feedback_name(s.feedback) << " feedback, "
       << format_number(s.duration_s) << " s at " << format_number(s.control_rate_hz)
       << " Hz control / " << format_number(s.plant_rate_hz) << " Hz plant, steady window t ≥ "
       << format_number(options.steady_from_s.value_or(0.5 * s.duration_s)) << " s\n";
  }
  md << "- overrides on every run, after the case's own: "
     << (options.overrides.empty() ? "none" : "`" + join(options.overrides, "`, `") + "`") << "\n\n"
     << "Per scenario: steady-state max and RMS position error |p − p_r|, max heading error, "
        "max velocity error; settling time (position error below "
     << format_number(RunOptions{}.settling_threshold_m)
     << " m from then on, — if never); share of control steps with the thrust saturated; "
        "thrust energy, the integral of |tau · nu| dt over the run.\n\n"
     << table << "\n"
     << "## Smaller steady error\n\n"
     << verdicts << "\n"
     << "## Cases\n\n";
  for (const CaseRuns& c : cases) {
    md << "- **" << c.study_case.name << "**: " << c.study_case.description << ". Overrides: "
       << (c.study_case.overrides.empty() ? "none"
                                          : "`" + join(c.study_case.overrides, "`, `") + "`")
       << "\n";
  }
  md << "\nTime series: `csv/<case>_<scenario>.csv`, "
     << (csv_every_max == 1 ? std::string("every control step")
                            : "one row per " + std::to_string(csv_every_max) + " control steps")
     << " (the table uses every step).";
  if (figures) {
    md << " Figures: `" << name << "_<case>.png` and `.svg` (script `" << name
       << "_<case>.gp`): position error norm (log scale) and applied thrust, scenarios overlaid.";
  }
  md << "\n";
  return md.str();
}

}  // namespace

std::vector<std::string> default_study_scenarios() { return {"t5.1", "t5.2"}; }

int run_study(const std::string& name, const std::vector<std::string>& scenarios,
              const BatchOptions& options, std::ostream& out) {
  std::vector<StudyCase> study;
  try {
    study = study_cases(name);
  } catch (const std::invalid_argument& e) {
    spdlog::error("--study: {}", e.what());
    return kBadInput;
  }
  if (scenarios.empty()) {
    spdlog::error("--study needs at least one scenario (--study-scenarios)");
    return kBadInput;
  }
  if (options.out_dir.empty()) {
    spdlog::error("--study needs --out DIR for its table and figures");
    return kBadInput;
  }

  // Load every case of every scenario first: a bad scenario or override fails before any run.
  std::vector<CaseRuns> cases;
  std::vector<std::string> labels;
  const fs::path out_dir(options.out_dir);
  try {
    for (const StudyCase& c : study) {
      CaseRuns cr{c, {}, {}};
      std::vector<std::string> overrides = c.overrides;
      overrides.insert(overrides.end(), options.overrides.begin(), options.overrides.end());
      for (const std::string& s : scenarios) cr.runs.push_back(prepare_run(s, overrides));
      assign_labels(cr.runs);
      cr.records.resize(cr.runs.size());
      cases.push_back(std::move(cr));
    }
    for (const PreparedRun& r : cases.front().runs) labels.push_back(r.label);
    create_output_dir(options.out_dir);
    create_output_dir((out_dir / "csv").string());
  } catch (const BatchError& e) {
    spdlog::error("{}", e.what());
    return e.code();
  }

  const size_t total = cases.size() * scenarios.size();
  size_t index = 0;
  long csv_every_max = 1;
  bool interrupted = false;
  std::vector<RunRecord> done;
  for (CaseRuns& c : cases) {
    for (size_t i = 0; i < c.runs.size() && !interrupted; ++i) {
      if (options.stop_requested && options.stop_requested()) {
        spdlog::warn("interrupted: stopping after {} of {} runs; writing the results so far", index,
                     total);
        interrupted = true;
        break;
      }
      const PreparedRun& run = c.runs[i];
      const double rows = run.setup.duration_s * run.setup.control_rate_hz + 1.0;
      const long every = std::max(1L, static_cast<long>(std::ceil(rows / kStudyCsvRows)));
      csv_every_max = std::max(csv_every_max, every);
      const std::string csv =
          (out_dir / "csv" / (c.study_case.name + "_" + run.label + ".csv")).string();
      ++index;
      try {
        c.records[i] = execute_run(run, options, csv, every,
                                   "study=" + name + " case=" + c.study_case.name + " index=" +
                                       std::to_string(index) + "/" + std::to_string(total));
      } catch (const BatchError& e) {
        spdlog::error("{}", e.what());
        return e.code();
      }
      done.push_back(*c.records[i]);
      if (c.records[i]->summary.stopped_early) interrupted = true;
    }
  }
  if (options.stop_requested && options.stop_requested()) interrupted = true;

  // Cases with at least one run done (all of them unless interrupted).
  std::vector<CaseRuns> reported;
  for (const CaseRuns& c : cases) {
    if (std::any_of(c.records.begin(), c.records.end(),
                    [](const auto& r) { return r.has_value(); })) {
      reported.push_back(c);
    }
  }
  const std::string table = study_table(reported, labels);
  std::string verdicts;
  for (const CaseRuns& c : reported) verdicts += verdict(c);
  out << table << "\n" << verdicts << std::flush;

  bool output_failed = false;
  const bool figures = !interrupted;
  try {
    const std::string md = (out_dir / (name + ".md")).string();
    write_text_file(md, study_markdown(name, reported.empty() ? cases : reported, labels, options,
                                       table, verdicts, figures, csv_every_max));
    spdlog::info("table written: {}", md);
  } catch (const BatchError& e) {
    spdlog::error("{}", e.what());
    output_failed = true;
  }
  if (!figures) {
    spdlog::warn("interrupted: figures skipped; {} holds the table and CSVs of the runs done",
                 options.out_dir);
  } else {
    for (const CaseRuns& c : cases) {
      OverlayPlotRequest plot;
      for (size_t i = 0; i < c.runs.size(); ++i) {
        if (!plottable(*c.records[i])) {
          spdlog::warn("case {} scenario {} left out of the figure: fewer than 2 samples",
                       c.study_case.name, c.runs[i].label);
          continue;
        }
        plot.runs.push_back({c.records[i]->csv_path, scheme_label(c.runs[i]), c.runs[i].label});
        plot.steady_from_s = std::max(plot.steady_from_s, c.records[i]->summary.steady_from_s);
      }
      if (plot.runs.empty()) continue;
      plot.out_dir = options.out_dir;
      plot.script_name = name + "_" + c.study_case.name + ".gp";
      plot.title = name + ": " + c.study_case.name + ", " + join(labels, " vs ");
      plot.figures = {{OverlayFigure::kErrorAndThrust, name + "_" + c.study_case.name}};
      try {
        for (const auto& f : render_overlay_plots(plot)) spdlog::info("plot written: {}", f);
      } catch (const std::exception& e) {
        const bool any_non_finite =
            std::any_of(c.records.begin(), c.records.end(),
                        [](const std::optional<RunRecord>& r) { return !r->summary.finite; });
        const ExitCode code =
            plot_failure(e, options, any_non_finite, "the figure of case " + c.study_case.name);
        if (code == kInterrupted) {
          interrupted = true;
          break;
        }
        if (code == kOutputError) {
          output_failed = true;
          break;  // gnuplot itself fails: the other cases would too
        }
      }
      if (options.stop_requested && options.stop_requested()) {
        spdlog::warn("interrupted: remaining figures skipped");
        interrupted = true;
        break;
      }
    }
  }
  return batch_exit_code(done, interrupted, output_failed);
}

}  // namespace alongside::sim::cli
