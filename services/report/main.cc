// alongside-report: a run report of a recorded voyage (issue 8).
//
//   alongside-report LOG                              markdown on stdout
//   alongside-report LOG --out report/                report.md, report.json, plots/ (PNG + SVG)
//   alongside-report LOG --json - --vessel-mmsi 257000002 --settle-band-m 0.2
//   alongside-report LOG --csv csv/                   also every channel as CSV
//
// LOG is one MCAP file of alongside-record or a rotated set (a directory, or the stem of
// <stem>_000.mcap ...), read with record::read_voyage. The analysis (runs, phases and their
// rules, every figure) is report_core.h's; the outputs report_render.h's. What the reader
// could not use (a torn tail, a bad chunk, fields of a newer schema) is listed in the report's
// "Log" section and logged as warnings.
//
// A short batch tool, not a fleet process: no DDS and no signal handling of its own (Ctrl-C
// ends it and the gnuplot it may be running; files already written stay).
//
// Exit codes: 0 report written; 1 bad option, or the log cannot be read (the message names the
// file, offset and reason); 3 an output could not be written (gnuplot missing or failing, a
// file not writable): the other outputs are still written.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "common/record/csv.h"
#include "common/record/voyage.h"
#include "services/common/fleet.h"
#include "services/report/report_core.h"
#include "services/report/report_render.h"

namespace {

namespace fs = std::filesystem;
using namespace alongside;

constexpr int kOutputFailed = 3;

// Writes `text` to `path` ("-": stdout). @return false after logging on failure.
bool write_output(const std::string& path, const std::string& text, const char* what) {
  if (path == "-") {
    std::cout << text << std::flush;
    return static_cast<bool>(std::cout);
  }
  std::error_code ec;
  const fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) {
    spdlog::error("cannot write the {} to {}", what, path);
    return false;
  }
  spdlog::info("{} written: {}", what, path);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "alongside-report: per run and per phase (approach, alongside, breakaway) errors in the "
      "form of the thesis's Table 3.4, settling time, thrust use and saturation, link figures "
      "(loss, gaps, mode time shares) of a log written by alongside-record; as markdown, JSON "
      "and gnuplot figures (xy track, errors, thrust, link timeline)."};
  app.footer(
      "With no output option the markdown goes to stdout. --out DIR writes DIR/report.md, "
      "DIR/report.json and DIR/plots/ unless --markdown, --json or --plots say otherwise.\n"
      "Exit codes: 0 written; 1 bad option or unreadable log; 3 an output failed (the others "
      "are still written).");
  std::string log_path, out_dir, markdown_path, json_path, plots_dir, csv_dir;
  std::string format = "both", log_level = "info";
  report::ReportOptions options;
  std::optional<std::uint32_t> vessel_mmsi, leader_mmsi;
  std::optional<double> report_interval_s;
  app.add_option("LOG", log_path,
                 "The log: an MCAP file, or a rotated set (directory, or stem of <stem>_000.mcap)")
      ->required();
  app.add_option("--out", out_dir, "Directory for report.md, report.json and plots/");
  app.add_option("--markdown", markdown_path, "Markdown report file, or - for stdout");
  app.add_option("--json", json_path, "JSON report file, or - for stdout");
  app.add_option("--plots", plots_dir, "Directory for the figures (and report.gp, their script)");
  app.add_option("--format", format, "Figure format: png, svg or both")
      ->check(CLI::IsMember({"png", "svg", "both"}))
      ->capture_default_str();
  app.add_option("--csv", csv_dir,
                 "Also write every channel of the log as CSV into this directory");
  app.add_option("--vessel-mmsi", vessel_mmsi, "Report only the runs of this follower vessel");
  app.add_option("--leader-mmsi", leader_mmsi,
                 "The leader, when the log has no CoordinationStatus to name it");
  app.add_option("--settle-band-m", options.settle_band_m,
                 "Settle band on the position error hypot(along, across), m (> 0)")
      ->check(service::positive_up_to(1e6, "--settle-band-m"))
      ->capture_default_str();
  double settle_band_deg = options.settle_heading_band_rad * 180.0 / std::numbers::pi;
  app.add_option("--settle-band-deg", settle_band_deg,
                 "Settle band on |heading error| as well, deg (0: the position error alone)")
      ->check(CLI::Range(0.0, 180.0))
      ->capture_default_str();
  app.add_option("--settle-hold-s", options.settle_hold_s,
                 "Time the error must stay in the band to count as settled, s (0: to the end of "
                 "the approach's segment)")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  app.add_option("--gap-intervals", options.gap_intervals,
                 "A gap is an interval between leader reports longer than this many nominal "
                 "intervals (> 1)")
      ->check(CLI::Range(1.000001, 1e9))
      ->capture_default_str();
  app.add_option("--report-interval-s", report_interval_s,
                 "The leader's nominal report interval, s (default: the median interval)")
      ->check(service::positive_up_to(1e6, "--report-interval-s"));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? service::kOk : service::kBadInput;
  }
  service::start_logging("alongside-report", log_level);

  options.settle_heading_band_rad = settle_band_deg * std::numbers::pi / 180.0;  // the one edge
  options.vessel_mmsi = vessel_mmsi;
  options.leader_mmsi = leader_mmsi;
  options.report_interval_s = report_interval_s;
  try {
    options.validate();
  } catch (const report::OptionError& e) {
    spdlog::error("bad option: {}", e.what());
    return service::kBadInput;
  }
  if (!out_dir.empty()) {
    if (markdown_path.empty()) markdown_path = (fs::path(out_dir) / "report.md").string();
    if (json_path.empty()) json_path = (fs::path(out_dir) / "report.json").string();
    if (plots_dir.empty()) plots_dir = (fs::path(out_dir) / "plots").string();
  }
  if (markdown_path.empty() && json_path.empty()) markdown_path = "-";
  if (markdown_path == "-" && json_path == "-") {
    spdlog::error("bad option: --markdown - and --json - would both write to stdout");
    return service::kBadInput;
  }

  record::Voyage voyage;
  try {
    voyage = record::read_voyage(log_path);
  } catch (const std::exception& e) {
    spdlog::error("cannot read the log {}: {}", log_path, e.what());
    return service::kBadInput;
  }
  for (const std::string& n : voyage.notes) spdlog::warn("log: {}", n);

  report::Report rep = report::analyse(voyage, options);
  rep.log_path = log_path;
  spdlog::info("{}: {} run(s), {} reporting MMSI(s), {} track(s)", log_path, rep.runs.size(),
               rep.links.size(), rep.tracks.size());
  if (!rep.no_runs_reason.empty()) spdlog::warn("{}", rep.no_runs_reason);

  bool ok = true;
  if (!csv_dir.empty()) {
    try {
      std::vector<std::string> csv_notes;
      const std::vector<std::string> files = record::write_csv(log_path, csv_dir, &csv_notes);
      for (const std::string& n : csv_notes) rep.notes.push_back("csv: " + n);
      spdlog::info("{} CSV file(s) written into {}", files.size(), csv_dir);
    } catch (const std::exception& e) {
      spdlog::error("CSV conversion into {} failed: {}", csv_dir, e.what());
      ok = false;
    }
  }

  std::vector<report::PlotFigure> plots;
  if (!plots_dir.empty()) {
    const report::PlotFormat pf = format == "png"   ? report::PlotFormat::kPng
                                  : format == "svg" ? report::PlotFormat::kSvg
                                                    : report::PlotFormat::kBoth;
    try {
      plots = report::render_plots(rep, plots_dir, pf);
      spdlog::info("{} figure(s) written into {}", plots.size(), plots_dir);
    } catch (const std::exception& e) {
      spdlog::error("figures into {} failed: {}", plots_dir, e.what());
      ok = false;
    }
  }

  if (!markdown_path.empty()) {
    std::string link_dir;
    if (!plots.empty()) {
      const fs::path base =
          markdown_path == "-" ? fs::current_path() : fs::absolute(markdown_path).parent_path();
      link_dir = fs::absolute(plots_dir).lexically_relative(base).string();
      if (link_dir == ".") link_dir.clear();
    }
    ok = write_output(markdown_path, report::render_markdown(rep, plots, link_dir),
                      "markdown report") &&
         ok;
  }
  if (!json_path.empty()) {
    ok = write_output(json_path, report::render_json(rep, plots), "JSON report") && ok;
  }
  return ok ? service::kOk : kOutputFailed;
}
