#pragma once
// Thesis-style figures of a run with gnuplot (Ch. 5 figures): xy-plot of leader, reference
// and follower; position and velocity errors x - x_r, x_dot - x_dot_r; estimation errors;
// thrust. Each figure is written as PNG and SVG.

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

}  // namespace alongside::sim
