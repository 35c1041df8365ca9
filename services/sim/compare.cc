#include "services/sim/compare.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <system_error>

#include "common/config/scenario_loader.h"
#include "common/sim/output.h"
#include "common/sim/scenario_setup.h"
#include "services/sim/plot.h"

namespace alongside::sim::cli {
namespace {

namespace fs = std::filesystem;

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : sep) + s;
  return out;
}

// The scenario cell of a table: the label, and what went wrong if something did.
std::string scenario_cell(const RunRecord& r) {
  std::string cell = r.run.label;
  if (!r.summary.finite) {
    cell += " (" + failure_text(r.summary) + ")";
  } else if (r.summary.stopped_early) {
    cell += " (interrupted at t=" + format_number(r.summary.duration_s) + " s)";
  }
  return cell;
}

std::string compare_table(const std::vector<RunRecord>& records) {
  const std::vector<std::string> header = {"scenario",
                                           "scheme",
                                           "feedback",
                                           "settling time (s)",
                                           "steady max position error (m)",
                                           "steady RMS position error (m)",
                                           "steady max heading error (rad)",
                                           "peak |X| (N)",
                                           "peak |Y| (N)",
                                           "peak |N| (N m)",
                                           "thrust energy (J)",
                                           "saturated fraction"};
  std::vector<std::vector<std::string>> rows;
  for (const RunRecord& r : records) {
    const Summary& s = r.summary;
    rows.push_back({scenario_cell(r), scheme_name(r.run.setup.scheme),
                    feedback_name(r.run.setup.feedback), format_settling(s.settling_time_s),
                    format_number(s.max_position_error_m), format_number(s.rms_position_error_m),
                    format_number(s.max_heading_error_rad), format_number(s.max_abs_tau_b.x()),
                    format_number(s.max_abs_tau_b.y()), format_number(s.max_abs_tau_b.z()),
                    format_number(s.thrust_energy_j), format_fraction(s.saturated_fraction)});
  }
  return markdown_table(header, rows);
}

// "t5.1: observer_controller, state feedback, 300 s at 100 Hz control / 200 Hz plant, steady
// window t >= 150 s".
std::string run_description(const RunRecord& r) {
  const SimulationSetup& s = r.run.setup;
  const std::string source =
      r.run.scenario_arg == r.run.label ? "" : " (" + r.run.scenario_arg + ")";
  return r.run.label + source + ": " + scheme_name(s.scheme) + ", " + feedback_name(s.feedback) +
         " feedback, " + format_number(s.duration_s) + " s at " + format_number(s.control_rate_hz) +
         " Hz control / " + format_number(s.plant_rate_hz) + " Hz plant, steady window t ≥ " +
         format_number(r.summary.steady_from_s) + " s";
}

std::string compare_markdown(const std::vector<RunRecord>& records, const BatchOptions& options,
                             const std::string& table, bool figures) {
  std::vector<std::string> labels;
  for (const RunRecord& r : records) labels.push_back(r.run.label);
  std::ostringstream md;
  md << "# Comparison: " << join(labels, " vs ") << "\n\n";
  for (const RunRecord& r : records) md << "- " << run_description(r) << "\n";
  md << "- overrides on every scenario: "
     << (options.overrides.empty() ? "none" : "`" + join(options.overrides, "`, `") + "`") << "\n\n"
     << table << "\n"
     << "Settling time: from then on the position error stays below "
     << format_number(RunOptions{}.settling_threshold_m)
     << " m (— if never). Steady values are over the steady window. Peak |tau|: the applied "
        "thrust (after saturation) over the whole run; thrust energy: the integral of "
        "|tau · nu| dt over the run; saturated fraction: share of control steps with an axis "
        "clipped.\n\n"
     << "Time series: ";
  std::vector<std::string> csvs;
  for (const RunRecord& r : records) {
    if (!r.csv_path.empty()) csvs.push_back("`" + fs::path(r.csv_path).filename().string() + "`");
  }
  md << join(csvs, ", ") << ".";
  if (figures) {
    md << " Figures (`.png`, `.svg`; script `compare.gp`): `compare_xy` (tracks), "
          "`compare_errors` (error norms, log scale), `compare_thrust` (applied thrust).";
  }
  md << "\n";
  return md.str();
}

}  // namespace

std::string scheme_name(Scheme s) {
  return s == Scheme::kObserverController ? "observer_controller" : "virtual_vehicle";
}

std::string feedback_name(Feedback f) { return f == Feedback::kState ? "state" : "output"; }

PreparedRun prepare_run(const std::string& scenario_arg,
                        const std::vector<std::string>& overrides) {
  PreparedRun p;
  p.scenario_arg = scenario_arg;
  p.overrides = overrides;
  try {
    p.setup = setup_from_config(config::load_scenario(scenario_arg, overrides));
    // The scheme the scenario names must exist: fail before the first run, not halfway.
    if (!p.setup.manipulator) (void)make_coordination_law(p.setup);
  } catch (const config::ConfigError& e) {
    throw BatchError(kBadInput, "scenario " + scenario_arg + " rejected: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw BatchError(kBadInput, "scenario " + scenario_arg + " rejected: " + e.what());
  }
  if (p.setup.scenario_id.empty()) p.setup.scenario_id = scenario_arg;
  p.label = p.setup.scenario_id;
  return p;
}

void assign_labels(std::vector<PreparedRun>& runs) {
  std::map<std::string, int> seen;
  for (PreparedRun& r : runs) {
    std::string label = r.setup.scenario_id;
    for (char& c : label) {
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) {
        c = '_';
      }
    }
    if (label.empty() || label.front() == '.') label.insert(0, "s");
    const int n = ++seen[label];
    r.label = n == 1 ? label : label + "-" + std::to_string(n);
  }
}

RunRecord execute_run(const PreparedRun& run, const BatchOptions& options,
                      const std::string& csv_path, long csv_every, const std::string& context) {
  RunRecord rec{run, {}, csv_path};
  std::ofstream csv_file;
  std::unique_ptr<CsvWriter> csv;
  if (!csv_path.empty()) {
    csv_file.open(csv_path);
    if (!csv_file) throw BatchError(kOutputError, "cannot open CSV file " + csv_path);
    csv = std::make_unique<CsvWriter>(csv_file);
  }
  RunOptions o;
  o.steady_from_s = options.steady_from_s;
  long step = 0;
  const long every = std::max(1L, csv_every);
  if (csv) {
    o.on_sample = [&](const Sample& s) {
      if (step++ % every == 0) {
        csv->write(s);
        ++rec.csv_rows;
      }
    };
  }
  bool announced = false;
  o.should_stop = [&options, &announced, &context] {
    if (!announced && options.stop_requested && options.stop_requested()) {
      announced = true;
      spdlog::warn("{}: stop requested; finishing this run first (a second signal cuts it short)",
                   context);
    }
    return options.abort_run && options.abort_run();
  };

  const SimulationSetup& setup = run.setup;
  spdlog::info(
      "run {} scenario={} scheme={} feedback={} duration_s={} control_rate_hz={} "
      "plant_rate_hz={} seed={}",
      context, run.label, scheme_name(setup.scheme), feedback_name(setup.feedback),
      setup.duration_s, setup.control_rate_hz, setup.plant_rate_hz, setup.seed);
  try {
    rec.summary = sim::run(setup, o);
  } catch (const std::invalid_argument& e) {
    throw BatchError(kBadInput, "scenario " + run.label + " cannot run: " + e.what());
  }
  if (csv) {
    csv_file.flush();
    if (!csv_file) throw BatchError(kOutputError, "writing CSV file " + csv_path + " failed");
  }
  const Summary& s = rec.summary;
  if (!s.finite) {
    spdlog::error("run {} scenario={} stopped: {}", context, run.label, failure_text(s));
  } else if (s.stopped_early) {
    spdlog::warn("run {} scenario={} interrupted at t={} s", context, run.label, s.duration_s);
  } else {
    spdlog::info(
        "done {} scenario={} settling_time_s={} steady_max_position_error_m={:.4g} "
        "steady_rms_position_error_m={:.4g} thrust_energy_j={:.4g} saturated_fraction={:.3f}",
        context, run.label, s.settling_time_s ? std::to_string(*s.settling_time_s) : "null",
        s.max_position_error_m, s.rms_position_error_m, s.thrust_energy_j, s.saturated_fraction);
  }
  return rec;
}

bool plottable(const RunRecord& r) { return !r.csv_path.empty() && r.csv_rows >= 2; }

std::string failure_text(const Summary& s) {
  if (s.finite) return "";
  if (!s.failure.empty()) return s.failure;
  return s.non_finite_signal + " non-finite at t=" + format_number(s.non_finite_time_s) + " s";
}

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string format_settling(const std::optional<double>& t_s) {
  return t_s ? format_number(*t_s) : "—";
}

std::string format_fraction(double f) {
  if (!std::isfinite(f)) return format_number(f);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", f);
  return buf;
}

std::string markdown_table(const std::vector<std::string>& header,
                           const std::vector<std::vector<std::string>>& rows) {
  const auto cell = [](const std::string& text) {
    std::string out;
    for (const char c : text) {
      if (c == '|') {
        out += "\\|";
      } else if (c == '\n' || c == '\r') {
        out += ' ';
      } else {
        out += c;
      }
    }
    return out;
  };
  std::ostringstream os;
  const auto row = [&](const std::vector<std::string>& cells) {
    os << "|";
    for (const auto& c : cells) os << " " << cell(c) << " |";
    os << "\n";
  };
  row(header);
  os << "|";
  for (size_t i = 0; i < header.size(); ++i) os << "---|";
  os << "\n";
  for (const auto& r : rows) row(r);
  return os.str();
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) throw BatchError(kOutputError, "cannot write " + path);
}

void create_output_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw BatchError(kOutputError, "cannot create output folder " + dir + ": " + ec.message());
  }
}

ExitCode plot_failure(const std::exception& e, const BatchOptions& options, bool any_non_finite,
                      const std::string& what) {
  if (options.stop_requested && options.stop_requested()) {
    spdlog::warn("interrupted while plotting {}: {}", what, e.what());
    return kInterrupted;
  }
  if (any_non_finite) {
    spdlog::warn("plotting {} failed, a run being non-finite: {}", what, e.what());
    return kNonFinite;
  }
  spdlog::error("plotting {} failed: {}", what, e.what());
  return kOutputError;
}

ExitCode batch_exit_code(const std::vector<RunRecord>& records, bool interrupted,
                         bool output_failed) {
  if (output_failed) return kOutputError;
  for (const RunRecord& r : records) {
    if (!r.summary.finite) return kNonFinite;
  }
  return interrupted ? kInterrupted : kOk;
}

int run_compare(const std::vector<std::string>& scenarios, const BatchOptions& options,
                std::ostream& out) {
  if (scenarios.size() < 2) {
    spdlog::error("--compare needs 2 scenarios at least, got {}", scenarios.size());
    return kBadInput;
  }
  std::vector<PreparedRun> runs;
  try {
    for (const std::string& s : scenarios) runs.push_back(prepare_run(s, options.overrides));
    assign_labels(runs);
    if (!options.out_dir.empty()) create_output_dir(options.out_dir);
  } catch (const BatchError& e) {
    spdlog::error("{}", e.what());
    return e.code();
  }

  std::vector<RunRecord> records;
  bool interrupted = false;
  const size_t n = runs.size();
  for (size_t i = 0; i < n; ++i) {
    if (options.stop_requested && options.stop_requested()) {
      spdlog::warn("interrupted: stopping after {} of {} runs; writing the results so far", i, n);
      interrupted = true;
      break;
    }
    const std::string csv = options.out_dir.empty()
                                ? ""
                                : (fs::path(options.out_dir) / (runs[i].label + ".csv")).string();
    try {
      records.push_back(
          execute_run(runs[i], options, csv, 1,
                      "batch=compare index=" + std::to_string(i + 1) + "/" + std::to_string(n)));
    } catch (const BatchError& e) {
      spdlog::error("{}", e.what());
      return e.code();
    }
    if (records.back().summary.stopped_early) {
      interrupted = true;
      break;
    }
  }
  if (options.stop_requested && options.stop_requested()) interrupted = true;

  const std::string table = compare_table(records);
  out << table << std::flush;

  bool output_failed = false;
  if (!options.out_dir.empty()) {
    const bool figures = !interrupted && std::any_of(records.begin(), records.end(), plottable);
    try {
      const std::string md = (fs::path(options.out_dir) / "compare.md").string();
      write_text_file(md, compare_markdown(records, options, table, figures));
      spdlog::info("table written: {}", md);
    } catch (const BatchError& e) {
      spdlog::error("{}", e.what());
      output_failed = true;
    }
    if (figures) {
      OverlayPlotRequest plot;
      std::vector<std::string> labels;
      for (const RunRecord& r : records) {
        if (!plottable(r)) {
          spdlog::warn("scenario {} left out of the figures: fewer than 2 samples", r.run.label);
          continue;
        }
        plot.runs.push_back({r.csv_path,
                             r.run.label + ": " + scheme_name(r.run.setup.scheme) + ", " +
                                 feedback_name(r.run.setup.feedback),
                             r.run.label});
        labels.push_back(r.run.label);
        plot.steady_from_s = std::max(plot.steady_from_s, r.summary.steady_from_s);
      }
      plot.out_dir = options.out_dir;
      plot.script_name = "compare.gp";
      plot.title = "comparison " + join(labels, " vs ");
      plot.figures = {{OverlayFigure::kTracks, "compare_xy"},
                      {OverlayFigure::kErrors, "compare_errors"},
                      {OverlayFigure::kThrust, "compare_thrust"}};
      try {
        for (const auto& f : render_overlay_plots(plot)) spdlog::info("plot written: {}", f);
      } catch (const std::exception& e) {
        const bool any_non_finite = std::any_of(
            records.begin(), records.end(), [](const RunRecord& r) { return !r.summary.finite; });
        const ExitCode c = plot_failure(e, options, any_non_finite, "the comparison figures");
        interrupted = interrupted || c == kInterrupted;
        output_failed = output_failed || c == kOutputError;
      }
    } else if (interrupted) {
      spdlog::warn("interrupted: figures skipped; {} holds the table and CSVs of the runs done",
                   options.out_dir);
    } else {
      spdlog::warn("no run has 2 samples to plot: figures skipped");
    }
  }
  return batch_exit_code(records, interrupted, output_failed);
}

}  // namespace alongside::sim::cli
