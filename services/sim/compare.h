#pragma once
// alongside-sim --compare: several scenarios run one after the other, side by side in one
// markdown table and in overlaid figures (as thesis Fig. 5.1 vs 5.2). Also the batch machinery
// --study (study.h) shares: exit codes, running one scenario of a batch, table formatting.

#include <functional>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/sim/simulation.h"

namespace alongside::sim::cli {

/// Exit codes of alongside-sim (main.cc documents them for the user).
enum ExitCode : int {
  kOk = 0,           ///< every run finished and stayed finite
  kBadInput = 1,     ///< bad command line, scenario or override
  kNonFinite = 2,    ///< a run produced a non-finite signal
  kOutputError = 3,  ///< an output could not be written (or gnuplot failed)
  kInterrupted = 4,  ///< SIGINT/SIGTERM; the outputs of the runs done are written
};

/// A batch failure that ends the batch with `code` (kBadInput or kOutputError).
class BatchError : public std::runtime_error {
 public:
  BatchError(ExitCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

/// What --compare and --study share.
struct BatchOptions {
  /// The global --set overrides, applied to every run (after a study case's own overrides, so
  /// that the command line has the last word).
  std::vector<std::string> overrides;
  /// Start of the steady window, s (--steady-from); absent: half of each run's duration.
  std::optional<double> steady_from_s;
  /// Output folder (--out); empty: the table goes to stdout only.
  std::string out_dir;
  /// Polled between runs: true ends the batch after the run in progress (first signal).
  std::function<bool()> stop_requested;
  /// Polled every control step: true cuts the run in progress short (second signal).
  std::function<bool()> abort_run;
};

/// A scenario of a batch, loaded and checked before any run starts.
struct PreparedRun {
  std::string scenario_arg;            ///< as given: builtin id or file
  std::string label;                   ///< unique in the batch, file-name safe (the scenario id)
  std::vector<std::string> overrides;  ///< every override applied, in order
  SimulationSetup setup;
};

/// A run of a batch and its result.
struct RunRecord {
  PreparedRun run;
  Summary summary;
  std::string csv_path;  ///< empty if no CSV was written
  long csv_rows = 0;     ///< data rows written to csv_path
};

/// Whether a run's CSV can be drawn (2 rows at least; a run that diverged at once cannot).
bool plottable(const RunRecord& r);

/// Loads `scenario_arg` (builtin id or file) with `overrides` and maps it to a setup.
/// @throws BatchError(kBadInput) naming the scenario and the problem.
PreparedRun prepare_run(const std::string& scenario_arg, const std::vector<std::string>& overrides);

/// Gives every run a unique, file-name safe label: the scenario id, characters other than
/// letters, digits, '.', '_' and '-' replaced by '_', and "-2", "-3", ... for repeats.
void assign_labels(std::vector<PreparedRun>& runs);

/// Runs one prepared scenario; writes every `csv_every`-th control step (the first included)
/// to `csv_path` unless it is empty. `context` prefixes the log lines ("batch=compare
/// index=1/2", ...).
/// @throws BatchError(kOutputError) if the CSV cannot be written, BatchError(kBadInput) if the
/// setup cannot run.
RunRecord execute_run(const PreparedRun& run, const BatchOptions& options,
                      const std::string& csv_path, long csv_every, const std::string& context);

/// "observer_controller" or "virtual_vehicle"; "state" or "output".
std::string scheme_name(Scheme s);
std::string feedback_name(Feedback f);

/// Why a run is not finite: "follower.nu_b[1] non-finite at t=3.2 s", or Summary::failure;
/// empty for a finite run.
std::string failure_text(const Summary& s);

/// A table cell for a number: 4 significant digits ("0.009445", "210.7", "1.235e+04"),
/// "nan"/"inf" as such.
std::string format_number(double v);
/// A settling time in s to 4 significant digits, or "—" if the run never settled.
std::string format_settling(const std::optional<double>& t_s);
/// A fraction in [0, 1] to 3 decimals.
std::string format_fraction(double f);

/// A GitHub-flavoured markdown table; '|' in cells is escaped.
std::string markdown_table(const std::vector<std::string>& header,
                           const std::vector<std::vector<std::string>>& rows);

/// Writes `text` to `path`. @throws BatchError(kOutputError).
void write_text_file(const std::string& path, const std::string& text);

/// Creates `dir` (and parents). @throws BatchError(kOutputError).
void create_output_dir(const std::string& dir);

/// Logs a failure to plot `what` and says how it counts: kInterrupted if a stop was requested
/// (Ctrl-C reaches gnuplot too, being in the same process group), kNonFinite if a drawn run
/// was not finite (a diverged run can leave a window gnuplot cannot draw; logged as a warning),
/// else kOutputError.
ExitCode plot_failure(const std::exception& e, const BatchOptions& options, bool any_non_finite,
                      const std::string& what);

/// The exit code of a finished batch: kOutputError > kNonFinite > kInterrupted > kOk.
ExitCode batch_exit_code(const std::vector<RunRecord>& records, bool interrupted,
                         bool output_failed);

/// alongside-sim --compare SCENARIO SCENARIO [...]: runs every scenario (2 at least) and
/// prints one markdown table row per scenario to `out`: scenario, scheme, feedback, settling
/// time (s), steady max and RMS position error (m), steady max heading error (rad), peak
/// |tau| X, Y (N) and N (N m) of the applied thrust, thrust energy (J), saturated fraction.
/// With options.out_dir: <out_dir>/compare.md (the table with a header naming scenarios,
/// rates and steady windows), <out_dir>/<label>.csv per scenario and the overlaid figures
/// compare_xy, compare_errors, compare_thrust (.png, .svg; script compare.gp).
/// @return the exit code.
int run_compare(const std::vector<std::string>& scenarios, const BatchOptions& options,
                std::ostream& out);

}  // namespace alongside::sim::cli
