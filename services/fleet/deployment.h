#pragma once
// The deployment of alongside-fleet: load a deployment file (services/fleet/deployment.proto,
// Protobuf text format), check it, resolve every process's binary, and build the command lines
// that give every process the same domain, profiles file and scaled clock.
//
// No process handling here (services/fleet/launcher.h runs the plan).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace alongside::fleet {

/// A deployment file that cannot be used. what() lists every problem found, one a line, each
/// as "<file>:<line>: <field path>: <what is wrong>" (line 0 when the field is not in the file).
class DeploymentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ProcessKind { kLeader, kVessel, kFollower, kMonitor, kRecord, kOther };

/// "leader", "vessel", "follower", "monitor", "record", "other".
const char* kind_name(ProcessKind kind);

/// Where default binaries are looked for (see find_binary).
struct BinarySearch {
  std::filesystem::path bin_dir;   ///< --bin-dir; empty: not given
  std::filesystem::path self_exe;  ///< the launcher's own executable (/proc/self/exe)
};

/// One process to start.
struct ProcessPlan {
  std::string name;
  ProcessKind kind = ProcessKind::kOther;
  std::filesystem::path binary;  ///< absolute
  std::string binary_from;       ///< deployment, bin-dir, build-tree, install-dir or PATH
  std::string config;            ///< builtin id or absolute file; empty: none passed
  std::vector<std::string> overrides;
  std::vector<std::string> args;
  std::string log_level = "info";
  bool console = false;
  std::string identity;  ///< DDS Security identity (when the plan is secure)
  std::string host;      ///< a Plan::hosts name; empty: the launching machine
};

/// A host of a multi-host deployment (deployment.proto Host, docs/hosts.md).
struct HostPlan {
  std::string name;
  std::string netns;    ///< network namespace standing in for it here; empty: this machine
  std::string address;  ///< IPv4 dotted quad; empty: none given
  int line = 0;         ///< of its `host {` in the deployment file (for later messages)
  int index = 0;        ///< position in the file's host list
};

/// A Fast DDS Discovery Server of the deployment (deployment.proto DiscoveryServer).
struct ServerPlan {
  std::string name;
  int id = 0;  ///< 0..255: position in ROS_DISCOVERY_SERVER
  std::string address;
  int port = 11811;
  bool remote = false;           ///< only named to the clients, not started here
  std::filesystem::path binary;  ///< absolute; empty when remote
  std::string binary_from;       ///< deployment or PATH
  std::string host;              ///< a Plan::hosts name; empty: the launching machine
};

/// How the launcher was told to secure the fleet: its command line, then the fallback.
struct SecurityChoice {
  std::filesystem::path dir;           ///< --security-dir; empty: not given
  bool insecure = false;               ///< --insecure
  std::filesystem::path fallback_dir;  ///< the build tree's development PKI; empty: none
};

/// A checked deployment with every default applied.
struct Plan {
  std::filesystem::path file;  ///< the deployment file, absolute
  std::string name;
  int domain = 0;
  double time_scale = 1.0;
  double duration_s = 0.0;  ///< scenario s; 0 = until stopped
  std::filesystem::path profiles;
  std::filesystem::path log_dir;  ///< empty: the default (default_log_dir)
  double start_delay_s = 2.0;
  double stop_timeout_s = 10.0;
  bool stop_on_failure = false;
  std::optional<double> origin_lat_deg;
  std::optional<double> origin_lon_deg;
  std::vector<ProcessPlan> processes;
  /// DDS Security: the PKI directory (absolute) every process gets, or insecure.
  std::filesystem::path security_dir;
  bool insecure = false;
  std::string security_from;  ///< command-line, deployment, environment or build-tree
  /// Discovery Servers (docs/discovery.md), in file order; empty: simple discovery.
  std::vector<ServerPlan> discovery_servers;
  /// Hosts (docs/hosts.md), in file order; empty: everything on the launching machine.
  std::vector<HostPlan> hosts;
  /// iproute2's `ip`, absolute, once check_hosts_runnable found it (a netns host is used).
  std::filesystem::path ip_binary;
};

/// Reads, parses (strictly) and checks `file`, resolves relative paths against its directory
/// and finds every binary. `default_profiles` is used when the file names none and
/// FASTDDS_DEFAULT_PROFILES_FILE is unset. Security, first given wins: `security` (the
/// command line), the file's security_dir / insecure, $ALONGSIDE_INSECURE=1,
/// $ALONGSIDE_SECURITY_DIR, security.fallback_dir; none is an error, as is a directory
/// without identity_ca.pem or without a process's identities/<identity>/cert.pem.
/// @throws DeploymentError listing every problem.
Plan load_deployment(const std::filesystem::path& file, const BinarySearch& search,
                     const std::filesystem::path& default_profiles,
                     const SecurityChoice& security = {});

/// The binary of a process of `kind` (not OTHER): bin_dir/alongside-<kind> when bin_dir is
/// given (and only there), else <exe dir>/../<kind>/alongside-<kind> (the build tree), else
/// <exe dir>/alongside-<kind> (installed side by side), else alongside-<kind> in PATH.
/// @return the path and where it was found, or nullopt; `tried` gets every candidate.
std::optional<std::pair<std::filesystem::path, std::string>> find_binary(
    ProcessKind kind, const BinarySearch& search, std::vector<std::string>* tried);

/// The command line of `p` (argv[0] = its binary) with the shared epoch (scenario t = 0, ns
/// since the Unix epoch).
std::vector<std::string> command_line(const Plan& plan, const ProcessPlan& p,
                                      std::int64_t epoch_unix_ns);

/// The command line of a Discovery Server the launcher starts (argv[0] = its binary):
/// "-i id -l address -p port".
std::vector<std::string> server_command_line(const ServerPlan& server);

/// ROS_DISCOVERY_SERVER's value for the plan's servers: "address:port" at each server's id
/// position, ';'-separated, empty positions for unused ids ("127.0.0.1:11811;127.0.0.1:11812").
/// Empty when the plan has no servers (simple discovery).
std::string discovery_server_list(const Plan& plan);

/// ALONGSIDE_* variables every child gets in its environment, "NAME=value", and
/// ROS_DISCOVERY_SERVER when the plan has Discovery Servers.
std::vector<std::string> fleet_environment(const Plan& plan, const ProcessPlan& p,
                                           std::int64_t epoch_unix_ns,
                                           const std::filesystem::path& log_dir);

/// The host named `name` in the plan, or nullptr (also for an empty name).
const HostPlan* find_host(const Plan& plan, const std::string& name);

/// Checks that this machine can launch the plan's processes and servers on their hosts: every
/// netns they use exists (/run/netns/NAME), `ip` is found (plan.ip_binary is set), and the
/// launcher runs as root (ip netns exec needs CAP_SYS_ADMIN). Nothing to check, and nothing
/// done, when no netns host is used. Not part of load_deployment: --check and --emit-systemd
/// work anywhere. @throws DeploymentError as load_deployment does (file:line: host[i].netns:).
void check_hosts_runnable(Plan& plan);

/// `argv` as the launcher runs it on `host`: unchanged on this machine (no host, or a host
/// without netns), else `ip netns exec NETNS argv...` (ip execs the program itself: the pid
/// the launcher gets, signals and waits on is the program's).
std::vector<std::string> on_host(const Plan& plan, const std::string& host,
                                 std::vector<std::string> argv);

/// One file of `alongside-fleet --emit-systemd`, relative to its directory.
struct EmittedFile {
  std::filesystem::path path;  ///< e.g. "h1/env/unrep_hosts-leader.env"
  std::string text;
  bool executable = false;
};

/// The directory name of the processes and servers with no host under --emit-systemd.
inline constexpr const char* kLocalHostDir = "local";

/// The systemd files that run the plan on its hosts (docs/hosts.md), one directory per host
/// (kLocalHostDir for what names no host; only `only_host` when not empty):
///   <host>/alongside-<kind>@.service   copies of the templates in `templates_dir`
///                                      (deploy/systemd) used on the host;
///   <host>/alongside-discovery-server@.service  a unit for fast-discovery-server, when the host
///                                      runs a Discovery Server (there is no template for it);
///   <host>/alongside-<deployment>-<name>.service  RECORDER and OTHER processes (no template);
///   <host>/env/<deployment>-<name>.env  the instance's /etc/alongside/%i.env: domain, profiles,
///                                      time scale, duration, scenario, security, the kind's
///                                      args, ROS_DISCOVERY_SERVER;
///   <host>/install.sh                  installs them and enables the instances, servers first.
/// No shared epoch is written (each process starts its clock when it starts): on real hosts
/// run at time scale 1 or add --epoch-unix-ns to ALONGSIDE_EXTRA_ARGS. Paths (profiles,
/// scenario files, security directory) are written as resolved here.
/// @throws DeploymentError for an unknown `only_host`, a missing template, or an argument that a
/// systemd environment variable cannot carry (white space, quotes, backslash, '$', '%').
std::vector<EmittedFile> systemd_files(const Plan& plan, const std::filesystem::path& templates_dir,
                                       const std::string& only_host = {});

/// fleet-logs/<name>-<UTC yyyymmddThhmmssZ> under the current directory.
std::filesystem::path default_log_dir(const std::string& deployment_name);

/// `argv` as one line a POSIX shell would split back into it.
std::string shell_quoted(const std::vector<std::string>& argv);

}  // namespace alongside::fleet
