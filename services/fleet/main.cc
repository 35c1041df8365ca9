// alongside-fleet: starts the whole fleet on this machine from a deployment file (which
// processes, which scenarios, which DDS domain; services/fleet/deployment.proto), gives every
// process the same scaled clock (one epoch = launch + start_delay_s), files and prefixes each
// process's output, reports a process that ends, and stops everything on SIGINT / SIGTERM.
//
//   alongside-fleet DEPLOYMENT.pbtxt [--check] [--log-dir DIR] [--bin-dir DIR]
//                   [--stop-on-failure] [--log-level L] [--domain N] [--duration-s S]
//   alongside-fleet DEPLOYMENT.pbtxt --emit-systemd DIR [--host NAME] [--systemd-templates DIR]
//
// Hosts (issue 10, docs/hosts.md): a process or Discovery Server on a host with a netns is
// started through `ip netns exec NETNS` (root needed); --emit-systemd writes, per host, the
// systemd units and environment files that run the deployment on real hosts, and launches
// nothing.
//
// Output: the launcher's own log (and fleet.log in the log directory) and every child line
// prefixed "[name] " on stderr; every child line also in <log_dir>/<name>.log; a console
// process's stdout on stdout. docs/operations.md is the guide.
//
// Exit codes: 0 every process exited 0 (or stopped cleanly on our stop); 1 bad options or
// deployment (the message names file, line and field); 3 a process failed (non-zero exit,
// killed by a signal, needed SIGKILL, or did not start).

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>

#include "services/common/fleet.h"
#include "services/fleet/deployment.h"
#include "services/fleet/launcher.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside::fleet {
namespace {

namespace fs = std::filesystem;

/// A fresh directory: `want`, or want-2, want-3, ... if it exists already.
fs::path fresh_dir(const fs::path& want) {
  fs::path p = want;
  for (int k = 2; fs::exists(p); ++k) p = fs::path(want.string() + "-" + std::to_string(k));
  return p;
}

}  // namespace

int run(int argc, char** argv) {
  CLI::App app{
      "alongside-fleet: starts the fleet processes of a deployment file on this machine on one "
      "DDS domain and one shared scaled clock, files and prefixes their logs, reports a process "
      "that ends, and stops them all on SIGINT/SIGTERM. See docs/operations.md."};
  std::string deployment_file;
  bool check = false;
  std::string log_dir;
  std::string bin_dir;
  bool stop_on_failure = false;
  std::optional<int> domain_override;
  std::optional<double> duration_override;
  std::string emit_dir;
  std::string emit_host;
  std::string templates_dir;
  std::string log_level = "info";
  app.add_option("deployment", deployment_file,
                 "Deployment file (Protobuf text format, services/fleet/deployment.proto), e.g. "
                 "deploy/fleets/unrep.pbtxt")
      ->required();
  app.add_flag("--check", check,
               "Validate the deployment, print the command line of every process, exit 0 (1 if "
               "invalid); starts nothing");
  app.add_option("--log-dir", log_dir,
                 "Directory for <name>.log per process and fleet.log (default: the deployment's "
                 "log_dir, else fleet-logs/<name>-<UTC time> under the current directory)");
  app.add_option("--bin-dir", bin_dir,
                 "Look for alongside-<kind> here only (default: the build tree next to this "
                 "binary, then this binary's directory, then PATH)");
  app.add_flag("--stop-on-failure", stop_on_failure,
               "Stop the whole fleet when a process fails (default: the deployment's "
               "stop_on_failure; else the others keep running)");
  app.add_option("--domain", domain_override,
                 "DDS domain for every process, 0..232, instead of the deployment's (two fleets on "
                 "one network)")
      ->check(CLI::Range(0, 232));
  app.add_option("--duration-s", duration_override,
                 "Scenario seconds every process runs, >= 0 (0: until stopped), instead of the "
                 "deployment's duration_s")
      ->check(CLI::NonNegativeNumber);
  auto* emit = app.add_option(
      "--emit-systemd", emit_dir,
      "Write the systemd units and environment files that run the deployment on its hosts, one "
      "directory per host (docs/hosts.md), and exit; starts nothing");
  app.add_option("--host", emit_host,
                 "With --emit-systemd: only this host's directory (\"local\": what names no host)")
      ->needs(emit);
  app.add_option("--systemd-templates", templates_dir,
                 "With --emit-systemd: the alongside-<kind>@.service templates (default: "
                 "../systemd next to the deployment file, else the source tree's deploy/systemd, "
                 "else /usr/local/share/alongside/systemd)")
      ->needs(emit);
  SecurityChoice security;
  std::string security_dir;
  app.add_option("--security-dir", security_dir,
                 "DDS Security: the fleet's PKI directory for every process (default: the "
                 "deployment's security_dir, else $ALONGSIDE_SECURITY_DIR, else the build tree's "
                 "development PKI " ALONGSIDE_DEV_PKI_DIR "; docs/security.md)");
  app.add_flag("--insecure", security.insecure,
               "Run the whole fleet WITHOUT DDS Security (labs and tests only; the console shows "
               "it in red); also $ALONGSIDE_INSECURE=1 when the deployment has no security_dir")
      ->excludes("--security-dir");
  app.add_option("--log-level", log_level, "The launcher's own log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kFleetOk : kFleetBadInput;
  }
  service::start_logging("alongside-fleet", log_level);

  BinarySearch search;
  search.bin_dir = bin_dir;
  std::error_code ec;
  search.self_exe = fs::read_symlink("/proc/self/exe", ec);
  Plan plan;
  try {
    security.dir = security_dir;
    if (fs::is_directory(ALONGSIDE_DEV_PKI_DIR, ec)) security.fallback_dir = ALONGSIDE_DEV_PKI_DIR;
    plan = load_deployment(deployment_file, search, ALONGSIDE_DEFAULT_PROFILES_FILE, security);
  } catch (const DeploymentError& e) {
    std::istringstream lines(e.what());
    for (std::string line; std::getline(lines, line);) {
      spdlog::error("deployment rejected: {}", line);
    }
    return kFleetBadInput;
  }
  plan.stop_on_failure = plan.stop_on_failure || stop_on_failure;
  if (domain_override) plan.domain = *domain_override;
  if (duration_override) plan.duration_s = *duration_override;

  if (!emit_dir.empty()) {
    fs::path templates = templates_dir;
    if (templates.empty()) {
      for (const fs::path& candidate :
           {plan.file.parent_path() / ".." / "systemd",
            fs::path(ALONGSIDE_DEFAULT_PROFILES_FILE).parent_path().parent_path() / "systemd",
            fs::path("/usr/local/share/alongside/systemd")}) {
        if (fs::is_regular_file(candidate / "alongside-leader@.service", ec)) {
          templates = candidate.lexically_normal();
          break;
        }
      }
    }
    try {
      const std::vector<EmittedFile> files = systemd_files(plan, templates, emit_host);
      for (const EmittedFile& f : files) {
        const fs::path path = fs::path(emit_dir) / f.path;
        fs::create_directories(path.parent_path());
        std::ofstream out(path, std::ios::out | std::ios::trunc);
        out << f.text;
        out.close();
        if (!out) throw std::runtime_error("cannot write " + path.string());
        if (f.executable) {
          fs::permissions(path,
                          fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                          fs::perm_options::add);
        }
        std::cout << path.string() << "\n";
      }
      spdlog::info("emitted systemd files={} dir={} templates={} (install.sh per host)",
                   files.size(), emit_dir, templates.string());
    } catch (const DeploymentError& e) {
      std::istringstream lines(e.what());
      for (std::string line; std::getline(lines, line);) {
        spdlog::error("cannot emit systemd files: {}", line);
      }
      return kFleetBadInput;
    } catch (const std::exception& e) {
      spdlog::error("cannot emit systemd files: {}", e.what());
      return kFleetBadInput;
    }
    return kFleetOk;
  }

  // Hosts standing in as network namespaces: they must exist, and we must be root.
  try {
    check_hosts_runnable(plan);
  } catch (const DeploymentError& e) {
    std::istringstream lines(e.what());
    for (std::string line; std::getline(lines, line);) {
      spdlog::error("deployment rejected: {}", line);
    }
    return kFleetBadInput;
  }
  const fs::path want_log_dir = !log_dir.empty()        ? fs::absolute(log_dir)
                                : !plan.log_dir.empty() ? plan.log_dir
                                                        : default_log_dir(plan.name);

  if (check) {
    const auto epoch_unix_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count() +
                               std::llround(plan.start_delay_s * 1e9);
    std::cout << "# deployment " << plan.name << " (" << plan.file.string() << "): ok, "
              << plan.processes.size() << " processes\n"
              << "# log_dir " << want_log_dir.string() << "\n"
              << "# epoch = launch + " << plan.start_delay_s << " s (here: " << epoch_unix_ns
              << ")\n";
    for (const ServerPlan& s : plan.discovery_servers) {
      std::cout << "# " << s.name << ": discovery server id=" << s.id << " " << s.address << ":"
                << s.port << (s.host.empty() ? std::string() : " host=" + s.host)
                << (s.remote ? " remote (not started here)\n" : "\n");
      if (!s.remote)
        std::cout << shell_quoted(on_host(plan, s.host, server_command_line(s))) << "\n";
    }
    if (!plan.discovery_servers.empty()) {
      std::cout << "# every process: ROS_DISCOVERY_SERVER=" << discovery_server_list(plan) << "\n";
    }
    for (const ProcessPlan& p : plan.processes) {
      std::cout << "# " << p.name << ": kind=" << kind_name(p.kind)
                << (p.host.empty() ? std::string() : " host=" + p.host)
                << " binary_from=" << p.binary_from << (p.console ? " console" : "") << "\n"
                << shell_quoted(on_host(plan, p.host, command_line(plan, p, epoch_unix_ns)))
                << "\n";
    }
    return kFleetOk;
  }

  // Explicit directories are used as they are; the default one is made fresh.
  const fs::path dir =
      log_dir.empty() && plan.log_dir.empty() ? fresh_dir(want_log_dir) : want_log_dir;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    spdlog::error("cannot create log_dir={}: {}", dir.string(), ec.message());
    return kFleetBadInput;
  }
  try {
    spdlog::default_logger()->sinks().push_back(
        std::make_shared<spdlog::sinks::basic_file_sink_mt>((dir / "fleet.log").string()));
    spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %n: %v");
    spdlog::flush_on(spdlog::level::trace);
    install_launcher_signals();
  } catch (const std::exception& e) {
    spdlog::error("start failed: {}", e.what());
    return kFleetBadInput;
  }
  LaunchSettings settings;
  settings.log_dir = dir;
  settings.stop_on_failure = plan.stop_on_failure;
  return run_fleet(plan, settings);
}

}  // namespace alongside::fleet

int main(int argc, char** argv) { return alongside::fleet::run(argc, argv); }
