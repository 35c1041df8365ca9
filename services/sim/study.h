#pragma once
// alongside-sim --study NAME: every case of a named study (common/sim/studies.h) run on every
// scenario, one table row per case with the scenarios side by side, and per case an overlaid
// figure of the scenarios. The scenarios are meant to be the schemes under comparison (the
// default t5.1 and t5.2: observer-controller and virtual vehicle on the same manoeuvre).

#include <ostream>
#include <string>
#include <vector>

#include "services/sim/compare.h"

namespace alongside::sim::cli {

/// Scenarios --study runs when --study-scenarios is not given.
std::vector<std::string> default_study_scenarios();

/// alongside-sim --study NAME --out DIR: runs every case of study `name` on every scenario
/// (case overrides first, then options.overrides) and writes
///   <out_dir>/<name>.md         one table, rows = cases; per scenario the steady max and RMS
///                               position error (m), max heading error (rad), max velocity
///                               error (m/s), settling time (s), saturated fraction, thrust
///                               energy (J); then one line per case saying which scenario had
///                               the smaller steady error; then the cases' overrides
///   <out_dir>/<name>_<case>.png, .svg   position error norm (log) and applied thrust of every
///                               scenario overlaid (script <name>_<case>.gp)
///   <out_dir>/csv/<case>_<label>.csv    the time series, every k-th control step (at most
///                               about 6000 rows: what the figures draw)
/// and prints the table and the per-case lines to `out`.
/// @return the exit code (kBadInput for an unknown study, naming the valid ones).
int run_study(const std::string& name, const std::vector<std::string>& scenarios,
              const BatchOptions& options, std::ostream& out);

/// Scenarios --study degradation runs when --study-scenarios is not given: t5.1
/// (observer-controller), t5.2 (virtual vehicle), t3.3 (observer-controller, output feedback).
std::vector<std::string> default_degradation_scenarios();

/// alongside-sim --study degradation --out DIR: every point of sim::degradation_points()
/// (loss rate 0-70 % independent and in 1 s bursts at 10 Hz; report period 0.1-10 s
/// lossless) on every scenario with seeds 1..`seeds` (overrides: the point's, seed, then
/// options.overrides), and writes
///   <out_dir>/degradation.md    per sweep a table, rows = swept value, per scenario the
///                               steady RMS and max position error (m), median and min-max
///                               over the seeds; then per scenario the RMS growth at 30 % loss
///                               and the longest report period holding station within 1 m
///   <out_dir>/degradation.csv   every run (sweep, x, scenario, seed, errors, report counts)
///   <out_dir>/csv/<sweep>_<scenario>.csv   the curves (median, min, max per point)
///   <out_dir>/degradation.png, .svg   the figure (script degradation.gp): RMS and max against
///                               loss rate and report period, log scales
/// and prints the tables and headlines to `out`. @return the exit code.
int run_degradation_study(const std::vector<std::string>& scenarios, int seeds,
                          const BatchOptions& options, std::ostream& out);

}  // namespace alongside::sim::cli
