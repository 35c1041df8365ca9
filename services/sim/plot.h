#pragma once
// Thesis-style figures with gnuplot (Ch. 5 figures). Each figure is written as PNG and SVG.
//
// render_plots: one run: xy-plot of leader, reference and follower; position and velocity
// errors x - x_r, x_dot - x_dot_r; estimation errors; thrust.
// render_overlay_plots: several runs overlaid, one colour per run, to compare them as the
// thesis compares schemes (Fig. 5.1 vs 5.2): tracks, error norms over time, thrust.

#include <string>
#include <vector>

namespace alongside::sim {

/// Renders the figures from a CSV written by CsvWriter into `out_dir` (created if missing).
/// @param title shown on every figure (scenario id and scheme).
/// @param steady_from_s start of the steady window, drawn as the "after settling" panels.
/// @return the paths of the files written.
/// @throws std::runtime_error naming the gnuplot command if gnuplot is missing or fails.
std::vector<std::string> render_plots(const std::string& csv_path, const std::string& out_dir,
                                      const std::string& title, double steady_from_s);

/// One run of an overlaid figure: a CSV written by CsvWriter (every row or every k-th) and its
/// legend entry.
struct OverlayRun {
  std::string csv_path;
  std::string label;
  /// Short name of the run (its scenario id) for "leader of <id>"; empty: the label.
  std::string id;
};

/// The overlaid figures render_overlay_plots can draw. Time figures have the transient in the
/// left column and the run after settling (t >= steady_from_s) in the right one.
enum class OverlayFigure {
  /// Tracks on the chart, north up, equal scaling: the follower of every run, with the leader
  /// and the reference vehicle of the first run.
  kTracks,
  /// Position error norm |p - p_r| (m), |heading error| (rad), velocity error norm (m/s) of
  /// every run; log-scale y.
  kErrors,
  /// Applied body-frame thrust X (N), Y (N), N (N m) of every run.
  kThrust,
  /// Position error norm (m, log-scale y) and applied thrust X, Y, N in one figure.
  kErrorAndThrust,
};

/// One figure to draw and its file stem (written as <out_dir>/<stem>.png and .svg).
struct OverlayOutput {
  OverlayFigure figure;
  std::string stem;
};

struct OverlayPlotRequest {
  std::vector<OverlayRun> runs;  ///< at least one; colours repeat (dashed) after six
  std::string out_dir;           ///< created if missing
  /// File name of the gnuplot script kept in out_dir, e.g. "compare.gp".
  std::string script_name;
  std::string title;           ///< shown on every figure
  double steady_from_s = 0.0;  ///< start of the "after settling" panels, s
  std::vector<OverlayOutput> figures;
};

/// Writes `script` (a gnuplot script that reads the variable-free paths it names and writes
/// <out_dir>/<stem>.png and .svg for every stem) as <out_dir>/<script_name>, runs
/// `gnuplot -d` on it and checks that every file was written. For figures drawn by their own
/// script (alongside-sim --study degradation).
/// @return the paths of the files written.
/// @throws std::runtime_error if the script cannot be written, gnuplot fails or a file is
///         missing.
std::vector<std::string> run_gnuplot_script(const std::string& out_dir,
                                            const std::string& script_name,
                                            const std::string& script,
                                            const std::vector<std::string>& stems);

/// Renders the overlaid figures of `request` with one gnuplot script (kept as
/// <out_dir>/<script_name>, rerunnable with `gnuplot <script_name>`).
/// @return the paths of the files written.
/// @throws std::runtime_error if a CSV lacks a column, gnuplot is missing or fails.
std::vector<std::string> render_overlay_plots(const OverlayPlotRequest& request);

}  // namespace alongside::sim
