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

/// ALONGSIDE_* variables every child gets in its environment, "NAME=value".
std::vector<std::string> fleet_environment(const Plan& plan, const ProcessPlan& p,
                                           std::int64_t epoch_unix_ns,
                                           const std::filesystem::path& log_dir);

/// fleet-logs/<name>-<UTC yyyymmddThhmmssZ> under the current directory.
std::filesystem::path default_log_dir(const std::string& deployment_name);

/// `argv` as one line a POSIX shell would split back into it.
std::string shell_quoted(const std::vector<std::string>& argv);

}  // namespace alongside::fleet
