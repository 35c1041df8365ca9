#include "services/fleet/deployment.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <spdlog/fmt/fmt.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "common/config/scenario_loader.h"
#include "common/security/identity.h"
#include "services/fleet/deployment.pb.h"

namespace alongside::fleet {
namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;

constexpr double kMaxTimeScale = 1000.0;  // dds::ScaledClock::kMaxTimeScale
constexpr int kMaxDomain = 232;
constexpr double kMaxDelayS = 3600.0;

/// Options the launcher sets itself; a process's `args` may not repeat them.
constexpr const char* kManagedOptions[] = {"--domain",       "--profiles",       "--time-scale",
                                           "--duration-s",   "--epoch-unix-ns",  "--log-level",
                                           "--config",       "--origin-lat-deg", "--origin-lon-deg",
                                           "--security-dir", "--identity",       "--insecure"};

/// Problems found so far, as "<file>:<line>: <field>: <message>".
class Issues {
 public:
  explicit Issues(std::string source) : source_(std::move(source)) {}
  void add(int line, const std::string& field, const std::string& message) {
    lines_.push_back(
        fmt::format("{}:{}: {}{}", source_, line, field.empty() ? "" : field + ": ", message));
  }
  void throw_if_any() const {
    if (lines_.empty()) return;
    std::string what;
    for (const auto& l : lines_) what += (what.empty() ? "" : "\n") + l;
    throw DeploymentError(what);
  }

 private:
  std::string source_;
  std::vector<std::string> lines_;
};

/// Records the parser's errors (line and column are 0-based there). The parser reports an
/// unknown field or enum value at the token after it, which may be on the next line: the
/// position is moved back to the offending name itself.
class ErrorCollector : public pb::io::ErrorCollector {
 public:
  ErrorCollector(Issues* issues, std::string_view text) : issues_(issues), text_(text) {}
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    int line1 = line + 1, column1 = column + 1;
    move_to_name(message, &line1, &column1);
    issues_->add(line1, field_named_in(message), fmt::format("{} (column {})", message, column1));
    ++count_;
  }
  int count() const { return count_; }

 private:
  /// The quoted name after the first of `markers` found in `message`, or "".
  static std::string quoted_after(const std::string& message,
                                  std::initializer_list<const char*> markers) {
    for (const char* marker : markers) {
      const auto start = message.find(marker);
      if (start == std::string::npos) continue;
      const auto begin = start + std::char_traits<char>::length(marker);
      const auto end = message.find('"', begin);
      if (end != std::string::npos) return message.substr(begin, end - begin);
    }
    return {};
  }
  /// The field a parser message is about: `has no field named "x"`, `for field "x"`, ...
  static std::string field_named_in(const std::string& message) {
    return quoted_after(message, {"has no field named \"", "for field \"", "field \""});
  }
  void move_to_name(const std::string& message, int* line, int* column) const {
    const std::string name =
        quoted_after(message, {"has no field named \"", "Unknown enumeration value of \""});
    if (name.empty() || *line <= 0) return;
    std::size_t limit = 0;
    for (int l = 1; l < *line; ++l) {
      limit = text_.find('\n', limit);
      if (limit == std::string_view::npos) return;
      ++limit;
    }
    limit = std::min(text_.size(), limit + static_cast<std::size_t>(std::max(*column - 1, 0)));
    const std::size_t pos = text_.rfind(name, limit);
    if (pos == std::string_view::npos) return;
    const std::size_t line_start = text_.rfind('\n', pos);
    *line =
        static_cast<int>(std::count(text_.begin(), text_.begin() + static_cast<long>(pos), '\n')) +
        1;
    *column =
        static_cast<int>(pos - (line_start == std::string_view::npos ? 0 : line_start + 1)) + 1;
  }
  Issues* issues_;
  std::string_view text_;
  int count_ = 0;
};

/// Line (1-based) of field `name` of the message whose locations `tree` holds; 0 if absent.
int line_of(const pb::TextFormat::ParseInfoTree* tree, const pb::Descriptor* d,
            const std::string& name, int index = -1) {
  if (tree == nullptr) return 0;
  const pb::FieldDescriptor* f = d->FindFieldByName(name);
  if (f == nullptr) return 0;
  const pb::TextFormat::ParseLocation loc =
      tree->GetLocation(f, f->is_repeated() ? std::max(index, 0) : -1);
  return loc.line >= 0 ? loc.line + 1 : 0;
}

bool is_executable_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

std::optional<fs::path> find_in_path(const std::string& program, std::vector<std::string>* tried) {
  const char* path_env = std::getenv("PATH");
  std::stringstream dirs(path_env != nullptr ? path_env : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / program;
    if (tried != nullptr) tried->push_back(candidate.string());
    if (is_executable_file(candidate)) return fs::absolute(candidate);
  }
  return std::nullopt;
}

std::string format_number(double v) { return fmt::format("{}", v); }

ProcessKind to_kind(Kind k) {
  switch (k) {
    case LEADER:
      return ProcessKind::kLeader;
    case VESSEL:
      return ProcessKind::kVessel;
    case FOLLOWER:
      return ProcessKind::kFollower;
    case MONITOR:
      return ProcessKind::kMonitor;
    case RECORDER:
      return ProcessKind::kRecord;
    default:
      return ProcessKind::kOther;
  }
}

bool takes_scenario(ProcessKind k) {
  return k == ProcessKind::kLeader || k == ProcessKind::kVessel || k == ProcessKind::kFollower ||
         k == ProcessKind::kMonitor;
}

}  // namespace

const char* kind_name(ProcessKind kind) {
  switch (kind) {
    case ProcessKind::kLeader:
      return "leader";
    case ProcessKind::kVessel:
      return "vessel";
    case ProcessKind::kFollower:
      return "follower";
    case ProcessKind::kMonitor:
      return "monitor";
    case ProcessKind::kRecord:
      return "record";
    case ProcessKind::kOther:
      break;
  }
  return "other";
}

namespace {
/// The default identity of a process: its kind's name ("recorder" for RECORDER, whose kind name
/// is "record"), or its own name for OTHER.
std::string default_identity(ProcessKind kind, const std::string& name) {
  if (kind == ProcessKind::kOther) return name;
  if (kind == ProcessKind::kRecord) return "recorder";
  return kind_name(kind);
}
}  // namespace

std::optional<std::pair<fs::path, std::string>> find_binary(ProcessKind kind,
                                                            const BinarySearch& search,
                                                            std::vector<std::string>* tried) {
  const std::string program = std::string("alongside-") + kind_name(kind);
  auto consider = [&](const fs::path& p) {
    if (tried != nullptr) tried->push_back(p.string());
    return is_executable_file(p);
  };
  if (!search.bin_dir.empty()) {
    const fs::path p = fs::absolute(search.bin_dir / program);
    if (consider(p)) return std::pair{p.lexically_normal(), std::string("bin-dir")};
    return std::nullopt;  // an explicit --bin-dir is the only place looked at
  }
  if (!search.self_exe.empty()) {
    const fs::path exe_dir = search.self_exe.parent_path();
    const fs::path build_tree = (exe_dir / ".." / kind_name(kind) / program).lexically_normal();
    if (consider(build_tree)) return std::pair{build_tree, std::string("build-tree")};
    const fs::path installed = exe_dir / program;
    if (consider(installed)) return std::pair{installed, std::string("install-dir")};
  }
  if (tried != nullptr) tried->push_back(program + " in PATH");
  if (auto p = find_in_path(program, nullptr)) return std::pair{*p, std::string("PATH")};
  return std::nullopt;
}

Plan load_deployment(const fs::path& file, const BinarySearch& search,
                     const fs::path& default_profiles, const SecurityChoice& security) {
  const std::string source = file.string();
  Issues issues(source);
  std::ifstream in(file);
  if (!in) {
    issues.add(0, "", "cannot read the deployment file");
    issues.throw_if_any();
  }
  std::stringstream text;
  text << in.rdbuf();

  // ---- parse, strictly (unknown fields and enum values are errors) -------------------------
  Deployment d;
  pb::TextFormat::ParseInfoTree tree;
  {
    const std::string content = text.str();
    ErrorCollector errors(&issues, content);
    pb::TextFormat::Parser parser;
    parser.RecordErrorsTo(&errors);
    parser.WriteLocationsTo(&tree);
    if (!parser.ParseFromString(content, &d)) {
      if (errors.count() == 0) issues.add(0, "", "cannot parse Protobuf text format");
      issues.throw_if_any();
    }
  }

  // ---- check and resolve ------------------------------------------------------------------
  const pb::Descriptor* dd = Deployment::descriptor();
  const pb::Descriptor* pd = Process::descriptor();
  const fs::path abs_file = fs::absolute(file).lexically_normal();
  const fs::path base = abs_file.parent_path();
  auto at = [&](const char* field) { return line_of(&tree, dd, field); };

  Plan plan;
  plan.file = abs_file;
  plan.name = d.name().empty() ? abs_file.stem().string() : d.name();
  if (!std::regex_match(plan.name, std::regex("[A-Za-z0-9][A-Za-z0-9._-]*"))) {
    issues.add(at("name"), "name",
               fmt::format("\"{}\" must match [A-Za-z0-9][A-Za-z0-9._-]* (it names the log "
                           "directory)",
                           plan.name));
  }
  if (d.domain() > static_cast<unsigned>(kMaxDomain)) {
    issues.add(at("domain"), "domain", fmt::format("{} is outside 0..{}", d.domain(), kMaxDomain));
  }
  plan.domain = static_cast<int>(std::min<unsigned>(d.domain(), kMaxDomain));
  if (d.has_time_scale()) plan.time_scale = d.time_scale();
  if (!std::isfinite(plan.time_scale) || !(plan.time_scale > 0.0) ||
      plan.time_scale > kMaxTimeScale) {
    issues.add(at("time_scale"), "time_scale",
               fmt::format("{} is outside (0, {}] (scenario s per wall s)", plan.time_scale,
                           kMaxTimeScale));
  }
  if (d.has_duration_s()) plan.duration_s = d.duration_s();
  if (!std::isfinite(plan.duration_s) || plan.duration_s < 0.0) {
    issues.add(at("duration_s"), "duration_s",
               fmt::format("{} must be >= 0 scenario s (0: until stopped)", plan.duration_s));
  }
  if (d.has_start_delay_s()) plan.start_delay_s = d.start_delay_s();
  if (!std::isfinite(plan.start_delay_s) || plan.start_delay_s < 0.0 ||
      plan.start_delay_s > kMaxDelayS) {
    issues.add(at("start_delay_s"), "start_delay_s",
               fmt::format("{} is outside [0, {}] wall s", plan.start_delay_s, kMaxDelayS));
  }
  if (d.has_stop_timeout_s()) plan.stop_timeout_s = d.stop_timeout_s();
  if (!std::isfinite(plan.stop_timeout_s) || !(plan.stop_timeout_s > 0.0) ||
      plan.stop_timeout_s > kMaxDelayS) {
    issues.add(at("stop_timeout_s"), "stop_timeout_s",
               fmt::format("{} is outside (0, {}] wall s", plan.stop_timeout_s, kMaxDelayS));
  }
  plan.stop_on_failure = d.stop_on_failure();
  if (d.has_origin_lat_deg()) {
    plan.origin_lat_deg = d.origin_lat_deg();
    if (!(std::abs(d.origin_lat_deg()) <= 90.0)) {
      issues.add(at("origin_lat_deg"), "origin_lat_deg",
                 fmt::format("{} is outside [-90, 90] deg", d.origin_lat_deg()));
    }
  }
  if (d.has_origin_lon_deg()) {
    plan.origin_lon_deg = d.origin_lon_deg();
    if (!(std::abs(d.origin_lon_deg()) <= 180.0)) {
      issues.add(at("origin_lon_deg"), "origin_lon_deg",
                 fmt::format("{} is outside [-180, 180] deg", d.origin_lon_deg()));
    }
  }
  if (!d.log_dir().empty()) plan.log_dir = fs::absolute(d.log_dir()).lexically_normal();

  // Profiles: the file's, else the environment's, else the build's default.
  if (!d.profiles().empty()) {
    plan.profiles = (base / d.profiles()).lexically_normal();
  } else if (const char* env = std::getenv("FASTDDS_DEFAULT_PROFILES_FILE");
             env != nullptr && *env != '\0') {
    plan.profiles = fs::absolute(env).lexically_normal();
  } else {
    plan.profiles = default_profiles;
  }
  if (std::error_code ec; !fs::is_regular_file(plan.profiles, ec)) {
    issues.add(at("profiles"), "profiles",
               fmt::format("profiles file not found: {}", plan.profiles.string()));
  }

  // Security: the command line, the file, the environment, the build's development PKI.
  if (d.insecure() && !d.security_dir().empty()) {
    issues.add(at("insecure"), "insecure", "insecure and security_dir exclude each other");
  }
  if (security.insecure) {
    plan.insecure = true;
    plan.security_from = "command-line";
  } else if (!security.dir.empty()) {
    plan.security_dir = fs::absolute(security.dir).lexically_normal();
    plan.security_from = "command-line";
  } else if (d.insecure()) {
    plan.insecure = true;
    plan.security_from = "deployment";
  } else if (!d.security_dir().empty()) {
    plan.security_dir = (base / d.security_dir()).lexically_normal();
    plan.security_from = "deployment";
  } else if (security::insecure_from_environment()) {
    plan.insecure = true;
    plan.security_from = "environment";
  } else if (const char* env = std::getenv("ALONGSIDE_SECURITY_DIR");
             env != nullptr && *env != '\0') {
    plan.security_dir = fs::absolute(env).lexically_normal();
    plan.security_from = "environment";
  } else if (!security.fallback_dir.empty()) {
    plan.security_dir = security.fallback_dir;
    plan.security_from = "build-tree";
  }
  const bool check_identities = !plan.insecure && !plan.security_dir.empty();
  if (!plan.insecure && plan.security_dir.empty()) {
    issues.add(at("security_dir"), "security_dir",
               "no DDS Security directory: set security_dir, alongside-fleet --security-dir or "
               "$ALONGSIDE_SECURITY_DIR (deploy/security/make-pki.sh makes one), or run "
               "insecure explicitly (insecure: true, --insecure)");
  } else if (check_identities) {
    if (std::error_code ec; !fs::is_regular_file(plan.security_dir / "identity_ca.pem", ec)) {
      issues.add(at("security_dir"), "security_dir",
                 fmt::format("{} is not a security directory (no identity_ca.pem; from {})",
                             plan.security_dir.string(), plan.security_from));
    }
  }

  if (d.process_size() == 0) issues.add(0, "process", "at least one process is needed");
  const std::regex name_pattern("[a-z][a-z0-9_-]*");
  const std::vector<std::string> builtin_ids = config::builtin_scenario_ids();
  std::map<std::string, int> first_line_of_name;
  int consoles = 0;
  for (int i = 0; i < d.process_size(); ++i) {
    const Process& p = d.process(i);
    const pb::TextFormat::ParseInfoTree* nested =
        tree.GetTreeForNested(dd->FindFieldByName("process"), i);
    const int process_line = line_of(&tree, dd, "process", i);
    auto line = [&](const char* field, int index = -1) {
      const int l = line_of(nested, pd, field, index);
      return l > 0 ? l : process_line;
    };
    auto field = [&](const char* f) { return fmt::format("process[{}].{}", i, f); };

    ProcessPlan plan_p;
    plan_p.name = p.name();
    if (!std::regex_match(p.name(), name_pattern)) {
      issues.add(line("name"), field("name"),
                 fmt::format("\"{}\" must match [a-z][a-z0-9_-]*", p.name()));
    } else if (const auto [it, fresh] = first_line_of_name.emplace(p.name(), line("name"));
               !fresh) {
      issues.add(
          line("name"), field("name"),
          fmt::format("duplicate process name \"{}\" (first at line {})", p.name(), it->second));
    }
    if (p.kind() == KIND_UNSPECIFIED) {
      issues.add(line("kind"), field("kind"),
                 "missing: LEADER, VESSEL, FOLLOWER, MONITOR, RECORDER or OTHER");
    }
    plan_p.kind = to_kind(p.kind());
    plan_p.console = p.console();
    if (p.console()) ++consoles;
    if (consoles > 1 && p.console()) {
      issues.add(line("console"), field("console"),
                 "only one process may own the console (stdout)");
    }
    plan_p.log_level = p.log_level().empty() ? "info" : p.log_level();
    static const std::vector<std::string> levels = {"trace", "debug", "info",
                                                    "warn",  "error", "off"};
    if (std::find(levels.begin(), levels.end(), plan_p.log_level) == levels.end()) {
      issues.add(
          line("log_level"), field("log_level"),
          fmt::format("\"{}\" is not trace, debug, info, warn, error or off", plan_p.log_level));
    }
    plan_p.identity = p.identity().empty() ? default_identity(plan_p.kind, p.name()) : p.identity();
    if (check_identities && !plan_p.identity.empty() &&
        !fs::is_regular_file(plan.security_dir / "identities" / plan_p.identity / "cert.pem")) {
      issues.add(line(p.identity().empty() ? "name" : "identity"), field("identity"),
                 fmt::format("no identity \"{}\" in {} (no identities/{}/cert.pem; make-pki.sh "
                             "issue makes one)",
                             plan_p.identity, plan.security_dir.string(), plan_p.identity));
    }
    plan_p.args.assign(p.args().begin(), p.args().end());
    plan_p.overrides.assign(p.set().begin(), p.set().end());
    if (plan_p.kind != ProcessKind::kOther) {
      for (int k = 0; k < p.args_size(); ++k) {
        const std::string& a = p.args(k);
        for (const char* managed : kManagedOptions) {
          if (a == managed || a.rfind(std::string(managed) + "=", 0) == 0) {
            issues.add(
                line("args", k), fmt::format("process[{}].args[{}]", i, k),
                fmt::format("{} is set by the deployment (use its field, not args)", managed));
          }
        }
      }
    }

    // Scenario.
    if (!takes_scenario(plan_p.kind)) {
      if (!p.config().empty() || p.set_size() > 0) {
        issues.add(line(p.config().empty() ? "set" : "config"),
                   field(p.config().empty() ? "set" : "config"),
                   fmt::format("a {} process takes no scenario", kind_name(plan_p.kind)));
      }
    } else if (!p.config().empty() || p.set_size() > 0) {
      if (p.config().empty()) {
        plan_p.config.clear();
      } else if (std::find(builtin_ids.begin(), builtin_ids.end(), p.config()) !=
                 builtin_ids.end()) {
        plan_p.config = p.config();
      } else {
        plan_p.config = (base / p.config()).lexically_normal().string();
      }
      if (!p.config().empty() && plan_p.config != p.config() &&
          !fs::is_regular_file(plan_p.config)) {
        issues.add(line("config"), field("config"),
                   fmt::format("neither a builtin scenario ({}) nor a file: {}",
                               fmt::join(builtin_ids, ","), plan_p.config));
      } else {
        // The same loader the process uses: a bad scenario fails here, not mid-start.
        try {
          (void)config::load_scenario(p.config().empty() ? "t5.1" : plan_p.config,
                                      plan_p.overrides);
        } catch (const std::exception& e) {
          issues.add(line(p.config().empty() ? "set" : "config"),
                     field(p.config().empty() ? "set" : "config"),
                     fmt::format("scenario rejected: {}", e.what()));
        }
      }
    }

    // Binary.
    if (!p.binary().empty()) {
      std::vector<std::string> tried;
      std::optional<fs::path> found;
      if (p.binary().find('/') != std::string::npos) {
        const fs::path candidate = (base / p.binary()).lexically_normal();
        tried.push_back(candidate.string());
        if (is_executable_file(candidate)) found = candidate;
      } else {
        found = find_in_path(p.binary(), &tried);
      }
      if (found) {
        plan_p.binary = *found;
        plan_p.binary_from = p.binary().find('/') != std::string::npos ? "deployment" : "PATH";
      } else {
        issues.add(
            line("binary"), field("binary"),
            fmt::format("not found or not executable: {}", p.binary().find('/') != std::string::npos
                                                               ? tried.front()
                                                               : p.binary() + " in PATH"));
      }
    } else if (plan_p.kind == ProcessKind::kOther) {
      issues.add(line("kind"), field("binary"), "an OTHER process needs a binary");
    } else if (p.kind() != KIND_UNSPECIFIED) {
      std::vector<std::string> tried;
      if (auto found = find_binary(plan_p.kind, search, &tried)) {
        plan_p.binary = found->first;
        plan_p.binary_from = found->second;
      } else {
        issues.add(line("kind"), field("binary"),
                   fmt::format("alongside-{} not found or not executable; tried {}",
                               kind_name(plan_p.kind), fmt::join(tried, ", ")));
      }
    }
    plan.processes.push_back(std::move(plan_p));
  }
  issues.throw_if_any();
  return plan;
}

std::vector<std::string> command_line(const Plan& plan, const ProcessPlan& p,
                                      std::int64_t epoch_unix_ns) {
  std::vector<std::string> argv{p.binary.string()};
  if (p.kind == ProcessKind::kOther) {
    argv.insert(argv.end(), p.args.begin(), p.args.end());
    return argv;
  }
  if (takes_scenario(p.kind)) {
    if (!p.config.empty()) argv.insert(argv.end(), {"--config", p.config});
    for (const auto& s : p.overrides) argv.insert(argv.end(), {"--set", s});
  }
  argv.insert(argv.end(),
              {"--domain", std::to_string(plan.domain), "--profiles", plan.profiles.string(),
               "--time-scale", format_number(plan.time_scale), "--duration-s",
               format_number(plan.duration_s), "--epoch-unix-ns", std::to_string(epoch_unix_ns)});
  if (plan.origin_lat_deg) {
    argv.insert(argv.end(), {"--origin-lat-deg", format_number(*plan.origin_lat_deg)});
  }
  if (plan.origin_lon_deg) {
    argv.insert(argv.end(), {"--origin-lon-deg", format_number(*plan.origin_lon_deg)});
  }
  argv.insert(argv.end(), {"--log-level", p.log_level});
  if (plan.insecure) {
    argv.emplace_back("--insecure");
  } else {
    argv.insert(argv.end(),
                {"--security-dir", plan.security_dir.string(), "--identity", p.identity});
  }
  argv.insert(argv.end(), p.args.begin(), p.args.end());
  return argv;
}

std::vector<std::string> fleet_environment(const Plan& plan, const ProcessPlan& p,
                                           std::int64_t epoch_unix_ns, const fs::path& log_dir) {
  return {
      "ALONGSIDE_FLEET=" + plan.name,
      "ALONGSIDE_PROCESS_NAME=" + p.name,
      "ALONGSIDE_DOMAIN=" + std::to_string(plan.domain),
      "ALONGSIDE_PROFILES=" + plan.profiles.string(),
      "ALONGSIDE_TIME_SCALE=" + format_number(plan.time_scale),
      "ALONGSIDE_DURATION_S=" + format_number(plan.duration_s),
      "ALONGSIDE_EPOCH_UNIX_NS=" + std::to_string(epoch_unix_ns),
      "ALONGSIDE_LOG_DIR=" + log_dir.string(),
      // Security for OTHER processes (fleet ones get flags); replaces inherited values.
      std::string("ALONGSIDE_INSECURE=") + (plan.insecure ? "1" : "0"),
      "ALONGSIDE_SECURITY_DIR=" + (plan.insecure ? std::string() : plan.security_dir.string()),
      "ALONGSIDE_IDENTITY=" + (plan.insecure ? std::string() : p.identity),
  };
}

fs::path default_log_dir(const std::string& deployment_name) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  return fs::absolute(fs::path("fleet-logs") / (deployment_name + "-" + stamp));
}

std::string shell_quoted(const std::vector<std::string>& argv) {
  std::string out;
  for (const auto& a : argv) {
    if (!out.empty()) out += ' ';
    const bool plain = !a.empty() && std::all_of(a.begin(), a.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) != 0 ||
             std::string_view("-_./=:,+@%").find(c) != std::string_view::npos;
    });
    if (plain) {
      out += a;
      continue;
    }
    out += '\'';
    for (char c : a) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    out += '\'';
  }
  return out;
}

}  // namespace alongside::fleet
