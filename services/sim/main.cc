// alongside-sim: runs one scenario closed loop in a single process, as fast as it can.
//
//   alongside-sim [SCENARIO] [--set path=value ...] [--csv FILE] [--summary-json FILE|-]
//                 [--steady-from S] [--plot DIR]
//   alongside-sim --compare SCENARIO SCENARIO [...] [--set ...] [--steady-from S] [--out DIR]
//   alongside-sim --study robustness --out DIR [--study-scenarios ID,ID,...] [--set ...]
//   alongside-sim --study degradation --out DIR [--study-scenarios ...] [--study-seeds N]
//
// SCENARIO is a builtin id (--list-scenarios) or a .pbtxt / .json file; default t5.1.
// --compare runs the scenarios one after the other and prints a markdown table, one row per
// scenario; with --out also compare.md, one CSV per scenario and overlaid figures (compare.h).
// --study runs every case of a study (common/sim/studies.h) on every scenario (study.h);
// --study degradation sweeps the link's loss rate and report period, several seeds a point.
// --set and --steady-from apply to every run of --compare and --study.
// Exit codes: 0 run(s) finished and finite; 1 bad command line or scenario; 2 a run produced a
// non-finite signal (the summary says which and when, "finite": false); 3 an output could not
// be written; 4 interrupted by SIGINT/SIGTERM (outputs so far are written). A single run stops
// at the first signal; --compare and --study finish the run in progress, write the table of
// the runs done (no figures) and exit 4, and a second signal cuts the run in progress short.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/output.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "common/sim/studies.h"
#include "services/sim/compare.h"
#include "services/sim/plot.h"
#include "services/sim/study.h"

namespace {

// SIGINT/SIGTERM received so far.
std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free int");
extern "C" void on_signal(int /*sig*/) { g_signals.fetch_add(1); }

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace alongside;
  using namespace alongside::sim::cli;  // ExitCode
  CLI::App app{
      "alongside-sim: closed-loop leader-follower simulation of one scenario (no DDS),\n"
      "deterministic for a seed. SCENARIO is a builtin id or a .pbtxt/.json file."};
  std::string scenario_arg = "t5.1";
  std::vector<std::string> overrides;
  std::string csv_path, summary_path, plot_dir, log_level = "info";
  std::optional<double> steady_from;
  bool list = false, help_config = false;
  std::string print_id;
  std::vector<std::string> compare_args;
  std::string study_name, out_dir;
  std::vector<std::string> study_scenarios = sim::cli::default_study_scenarios();
  int study_seeds = 5;
  CLI::Option* scenario_opt =
      app.add_option("scenario", scenario_arg,
                     "Builtin scenario id (" + joined(config::builtin_scenario_ids()) +
                         ") or a scenario file (.pbtxt, .txtpb, .json)")
          ->capture_default_str();
  app.add_option("--set", overrides,
                 "Override one field by its path, e.g. --set reference.distance_m=3 "
                 "(repeatable; see --help-config)");
  CLI::Option* csv_opt =
      app.add_option("--csv", csv_path, "Write the time series (one row per control step) to FILE");
  CLI::Option* summary_opt = app.add_option(
      "--summary-json", summary_path, "Write the run summary as JSON to FILE, or - for stdout");
  app.add_option("--steady-from", steady_from,
                 "Start of the steady-state window, s (default: half the duration)")
      ->check(CLI::NonNegativeNumber);
  CLI::Option* plot_opt = app.add_option(
      "--plot", plot_dir, "Render the thesis-style figures (PNG and SVG) into DIR with gnuplot");
  CLI::Option* compare_opt =
      app.add_option("--compare", compare_args,
                     "Run 2 or more scenarios (ids or files) and print a markdown table, one row "
                     "per scenario: settling time, steady errors, peak thrust, thrust energy, "
                     "saturation; --set and --steady-from apply to each; with --out also "
                     "compare.md, a CSV per scenario and overlaid figures")
          ->expected(2, -1);
  CLI::Option* study_opt =
      app.add_option("--study", study_name,
                     "Run a study: every case on every --study-scenarios scenario, into --out DIR "
                     "(NAME.md table and per-case overlaid figures); studies: " +
                         joined(sim::study_names()))
          ->check(CLI::IsMember(sim::study_names()));
  CLI::Option* study_scenarios_opt =
      app.add_option("--study-scenarios", study_scenarios,
                     "Comma-separated scenarios (ids or files) --study compares, usually one per "
                     "scheme")
          ->delimiter(',')
          ->capture_default_str();
  study_scenarios_opt->description(
      "Comma-separated scenarios (ids or files) --study compares, usually one per scheme "
      "(degradation: default t5.1,t5.2,t3.3)");
  CLI::Option* study_seeds_opt =
      app.add_option("--study-seeds", study_seeds,
                     "Seeds per point of --study degradation (1..N; median and min-max)")
          ->check(CLI::Range(1, 100))
          ->capture_default_str();
  CLI::Option* out_opt = app.add_option(
      "--out", out_dir, "Output folder of --compare (optional) and --study (required)");
  compare_opt->excludes(scenario_opt)
      ->excludes(csv_opt)
      ->excludes(summary_opt)
      ->excludes(plot_opt)
      ->excludes(study_opt);
  study_opt->excludes(scenario_opt)->excludes(csv_opt)->excludes(summary_opt)->excludes(plot_opt);
  study_scenarios_opt->needs(study_opt);
  study_seeds_opt->needs(study_opt);
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_flag("--list-scenarios", list, "List the builtin scenario ids and exit");
  app.add_option("--print-scenario", print_id,
                 "Print a builtin scenario in text format (a complete example config) and exit");
  app.add_flag(
      "--help-config", help_config,
      "Describe every scenario field (unit, range, default) and the --set syntax, and exit");
  try {
    app.parse(argc, argv);
    if (*out_opt && !*compare_opt && !*study_opt) {
      throw CLI::ValidationError("--out", "is the output folder of --compare or --study");
    }
    if (*study_opt && !*out_opt) {
      throw CLI::ValidationError("--study", "needs --out DIR for its table and figures");
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  auto logger = spdlog::stderr_color_mt("alongside-sim");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %n: %v");
  spdlog::set_level(spdlog::level::from_str(log_level));

  if (list) {
    for (const auto& id : config::builtin_scenario_ids()) std::cout << id << '\n';
    return kOk;
  }
  if (help_config) {
    std::cout << config::describe_schema();
    return kOk;
  }
  try {
    if (!print_id.empty()) {
      std::cout << config::builtin_scenario_text(print_id);
      return kOk;
    }
  } catch (const config::ConfigError& e) {
    spdlog::error("{}", e.what());
    return kBadInput;
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  if (*compare_opt || *study_opt) {
    sim::cli::BatchOptions batch;
    batch.overrides = overrides;
    batch.steady_from_s = steady_from;
    batch.out_dir = out_dir;
    batch.stop_requested = [] { return g_signals.load() >= 1; };
    batch.abort_run = [] { return g_signals.load() >= 2; };
    if (*compare_opt) return sim::cli::run_compare(compare_args, batch, std::cout);
    if (study_name == "degradation") {
      if (!*study_scenarios_opt) study_scenarios = sim::cli::default_degradation_scenarios();
      return sim::cli::run_degradation_study(study_scenarios, study_seeds, batch, std::cout);
    }
    return sim::cli::run_study(study_name, study_scenarios, batch, std::cout);
  }

  config::Scenario scenario;
  sim::SimulationSetup setup;
  try {
    scenario = config::load_scenario(scenario_arg, overrides);
    setup = sim::setup_from_config(scenario);
  } catch (const config::ConfigError& e) {
    spdlog::error("scenario rejected: {}", e.what());
    return kBadInput;
  } catch (const std::invalid_argument& e) {
    spdlog::error("scenario {} rejected: {}", scenario_arg, e.what());
    return kBadInput;
  }
  if (setup.scenario_id.empty()) setup.scenario_id = scenario_arg;

  // The CSV goes where asked; --plot without --csv writes it into the plot folder.
  std::string csv_out = csv_path;
  if (csv_out.empty() && !plot_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(plot_dir, ec);
    csv_out = (std::filesystem::path(plot_dir) / "timeseries.csv").string();
  }
  std::ofstream csv_file;
  std::unique_ptr<sim::CsvWriter> csv;
  if (!csv_out.empty()) {
    csv_file.open(csv_out);
    if (!csv_file) {
      spdlog::error("cannot open --csv file {} for writing", csv_out);
      return kOutputError;
    }
    csv = std::make_unique<sim::CsvWriter>(csv_file);
  }

  sim::RunOptions options;
  options.steady_from_s = steady_from;
  if (csv) options.on_sample = [&csv](const sim::Sample& s) { csv->write(s); };
  options.should_stop = [] { return g_signals.load() >= 1; };

  spdlog::info(
      "run scenario={} scheme={} feedback={} duration_s={} control_rate_hz={} plant_rate_hz={} "
      "seed={}",
      setup.scenario_id, sim::cli::scheme_name(setup.scheme),
      sim::cli::feedback_name(setup.feedback), setup.duration_s, setup.control_rate_hz,
      setup.plant_rate_hz, setup.seed);
  sim::Summary summary;
  try {
    summary = sim::run(setup, options);
  } catch (const std::invalid_argument& e) {
    spdlog::error("scenario {} cannot run: {}", setup.scenario_id, e.what());
    return kBadInput;
  }
  if (csv) {
    csv_file.flush();
    if (!csv_file) {
      spdlog::error("writing --csv file {} failed", csv_out);
      return kOutputError;
    }
  }

  int code = kOk;
  if (!summary.finite && !summary.failure.empty()) {
    spdlog::error("run stopped at t={} s: {}", summary.duration_s, summary.failure);
    code = kNonFinite;
  } else if (!summary.finite) {
    spdlog::error("run stopped: signal {} became non-finite at t={} s", summary.non_finite_signal,
                  summary.non_finite_time_s);
    code = kNonFinite;
  } else if (summary.stopped_early) {
    spdlog::warn("run interrupted at t={} s; outputs cover the run so far", summary.duration_s);
    code = kInterrupted;
  } else {
    spdlog::info(
        "done scenario={} settling_time_s={} steady_max_position_error_m={:.4g} "
        "steady_rms_position_error_m={:.4g}",
        setup.scenario_id,
        summary.settling_time_s ? std::to_string(*summary.settling_time_s) : "null",
        summary.max_position_error_m, summary.rms_position_error_m);
  }

  const std::string json = sim::summary_json(summary);
  if (summary_path == "-") {
    std::cout << json << std::endl;
  } else if (!summary_path.empty()) {
    std::ofstream out(summary_path);
    out << json << '\n';
    if (!out) {
      spdlog::error("cannot write --summary-json file {}", summary_path);
      return kOutputError;
    }
  }

  if (!plot_dir.empty()) {
    try {
      const std::string title =
          setup.scenario_id + " (" + summary.scheme + ", " + summary.feedback + " feedback)";
      for (const auto& f : sim::render_plots(csv_out, plot_dir, title, summary.steady_from_s)) {
        spdlog::info("plot written: {}", f);
      }
    } catch (const std::exception& e) {
      spdlog::error("plotting failed: {}", e.what());
      return kOutputError;
    }
  }
  return code;
}
