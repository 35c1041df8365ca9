#pragma once
// alongside-report's outputs (issue 8): a report_core Report as markdown (tables in the form of
// the thesis's Table 3.4: mean and max |error| per phase, m, m, deg), as JSON, and as gnuplot
// figures (PNG and/or SVG): the xy track in the local NED plane (north up, east right; the
// leader's and vessels' tracks, traffic only when there is neither), errors vs time, thrust vs
// time, and the link timeline (the follower's mode as coloured bands, the
// leader's report arrivals and the interval between them).
//
// Units: SI inside; the heading error is converted to degrees here only, at the edge (the
// column names say "deg"). JSON keys carry their unit (_m, _s, _rad, _deg, _n, _nm, _ns, _nms).

#include <string>
#include <vector>

#include "services/report/report_core.h"

namespace alongside::report {

enum class PlotFormat { kPng, kSvg, kBoth };

/// One drawn figure: written as <dir>/<stem>.png and/or .svg.
struct PlotFigure {
  std::string title;
  std::string stem;
  std::vector<std::string> files;  ///< the paths written, PNG first
};

/// Writes the figures' data files and one gnuplot script (<dir>/report.gp, kept so that the
/// figures can be redrawn or edited: `cd <dir> && gnuplot report.gp`) into `dir` (created if
/// missing), runs `gnuplot -d` on it and checks that every file was written and is not empty.
/// A figure with nothing to draw (no track, no thrust command) is left out.
/// @throws std::runtime_error naming the directory, the command or the file if the directory
///         cannot be written, gnuplot is missing or fails, or a file is missing or empty.
std::vector<PlotFigure> render_plots(const Report& report, const std::string& dir,
                                     PlotFormat format);

/// The report as markdown. `plots` (from render_plots) are linked as images at
/// <plots_link_dir>/<file name> (PNG if drawn, else SVG); plots_link_dir is relative to the
/// markdown file ("" for the same directory).
std::string render_markdown(const Report& report, const std::vector<PlotFigure>& plots = {},
                            const std::string& plots_link_dir = "");

/// The report as one JSON document (pretty-printed, 2 spaces), without the plot series.
std::string render_json(const Report& report, const std::vector<PlotFigure>& plots = {});

}  // namespace alongside::report
