#include "services/fleet/deployment.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <spdlog/fmt/fmt.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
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

  // Hosts (docs/hosts.md): before the processes and servers, which name them.
  const pb::Descriptor* hd = Host::descriptor();
  static const std::regex ipv4(R"(([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3}))");
  auto is_ipv4 = [](const std::string& a) {
    std::smatch m;
    bool ok = std::regex_match(a, m, ipv4);
    for (std::size_t k = 1; ok && k <= 4; ++k) ok = std::stoi(m[k]) <= 255;
    return ok;
  };
  std::map<std::string, int> first_line_of_host, first_line_of_address, first_line_of_netns;
  for (int i = 0; i < d.host_size(); ++i) {
    const Host& h = d.host(i);
    const pb::TextFormat::ParseInfoTree* nested =
        tree.GetTreeForNested(dd->FindFieldByName("host"), i);
    const int host_line = line_of(&tree, dd, "host", i);
    auto line = [&](const char* f) {
      const int l = line_of(nested, hd, f);
      return l > 0 ? l : host_line;
    };
    auto field = [&](const char* f) { return fmt::format("host[{}].{}", i, f); };
    HostPlan hp{h.name(), h.netns(), h.address(), host_line, i};
    if (!std::regex_match(h.name(), name_pattern)) {
      issues.add(line("name"), field("name"),
                 fmt::format("\"{}\" must match [a-z][a-z0-9_-]*", h.name()));
    } else if (h.name() == kLocalHostDir) {
      issues.add(line("name"), field("name"),
                 fmt::format("\"{}\" is reserved (what names no host: the launching machine)",
                             kLocalHostDir));
    } else if (const auto [it, fresh] = first_line_of_host.emplace(h.name(), line("name"));
               !fresh) {
      issues.add(line("name"), field("name"),
                 fmt::format("duplicate host \"{}\" (first at line {})", h.name(), it->second));
    }
    if (!h.netns().empty()) {
      if (!std::regex_match(h.netns(), std::regex("[A-Za-z0-9][A-Za-z0-9_.-]*")) ||
          h.netns().size() > 200) {
        issues.add(
            line("netns"), field("netns"),
            fmt::format("\"{}\" is not a network namespace name ([A-Za-z0-9][A-Za-z0-9_.-]*)",
                        h.netns()));
      } else if (const auto [it, fresh] = first_line_of_netns.emplace(h.netns(), line("netns"));
                 !fresh) {
        issues.add(line("netns"), field("netns"),
                   fmt::format("netns \"{}\" is already another host's (line {}): one namespace "
                               "stands in for one host",
                               h.netns(), it->second));
      }
    }
    if (!h.address().empty()) {
      if (!is_ipv4(h.address())) {
        issues.add(line("address"), field("address"),
                   fmt::format("\"{}\" is not an IPv4 address a.b.c.d", h.address()));
      } else if (const auto [it, fresh] =
                     first_line_of_address.emplace(h.address(), line("address"));
                 !fresh) {
        issues.add(line("address"), field("address"),
                   fmt::format("{} is already another host's (line {})", h.address(), it->second));
      }
    }
    plan.hosts.push_back(std::move(hp));
  }
  auto known_hosts = [&] {
    std::vector<std::string> names;
    for (const HostPlan& h : plan.hosts) names.push_back(h.name);
    return names.empty() ? std::string("none: the deployment has no host entries")
                         : fmt::format("{}", fmt::join(names, ", "));
  };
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
    plan_p.host = p.host();
    if (!p.host().empty() && find_host(plan, p.host()) == nullptr) {
      issues.add(line("host"), field("host"),
                 fmt::format("unknown host \"{}\" (hosts: {})", p.host(), known_hosts()));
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

  // Discovery Servers (docs/discovery.md).
  const pb::Descriptor* sd = DiscoveryServer::descriptor();
  std::map<int, int> first_line_of_id;
  std::map<std::string, int> first_line_of_endpoint;
  for (int i = 0; i < d.discovery_server_size(); ++i) {
    const DiscoveryServer& s = d.discovery_server(i);
    const pb::TextFormat::ParseInfoTree* nested =
        tree.GetTreeForNested(dd->FindFieldByName("discovery_server"), i);
    const int server_line = line_of(&tree, dd, "discovery_server", i);
    auto line = [&](const char* f) {
      const int l = line_of(nested, sd, f);
      return l > 0 ? l : server_line;
    };
    auto field = [&](const char* f) { return fmt::format("discovery_server[{}].{}", i, f); };
    ServerPlan sp;
    sp.name = s.name();
    if (!std::regex_match(s.name(), name_pattern)) {
      issues.add(line("name"), field("name"),
                 fmt::format("\"{}\" must match [a-z][a-z0-9_-]*", s.name()));
    } else if (const auto [it, fresh] = first_line_of_name.emplace(s.name(), line("name"));
               !fresh) {
      issues.add(line("name"), field("name"),
                 fmt::format("duplicate name \"{}\" (first at line {}; servers and processes "
                             "share the log directory)",
                             s.name(), it->second));
    }
    if (s.id() > 255) {
      issues.add(line("id"), field("id"), fmt::format("{} is outside 0..255", s.id()));
    } else if (const auto [it, fresh] =
                   first_line_of_id.emplace(static_cast<int>(s.id()), line("id"));
               !fresh) {
      issues.add(line("id"), field("id"),
                 fmt::format("duplicate server id {} (first at line {})", s.id(), it->second));
    }
    sp.id = static_cast<int>(std::min<unsigned>(s.id(), 255));
    sp.address = s.address();
    sp.host = s.host();
    const HostPlan* server_host = find_host(plan, s.host());
    bool host_problem = false;
    if (!s.host().empty() && server_host == nullptr) {
      issues.add(line("host"), field("host"),
                 fmt::format("unknown host \"{}\" (hosts: {})", s.host(), known_hosts()));
      host_problem = true;
    } else if (server_host != nullptr && s.address().empty()) {
      if (server_host->address.empty()) {
        issues.add(line("host"), field("address"),
                   fmt::format("missing: neither the server nor its host \"{}\" (line {}) gives "
                               "an address (set host[{}].address)",
                               server_host->name, server_host->line, server_host->index));
        host_problem = true;
      }
      sp.address = server_host->address;
    } else if (server_host != nullptr && !server_host->address.empty() &&
               s.address() != server_host->address) {
      issues.add(
          line("address"), field("address"),
          fmt::format("{} is not the address of its host \"{}\" ({}, line {}): leave it "
                      "out to use the host's",
                      s.address(), server_host->name, server_host->address, server_host->line));
    }
    const bool address_ok = is_ipv4(sp.address);
    if (host_problem) {
      // said above
    } else if (sp.address.empty()) {
      issues.add(line("address"), field("address"),
                 "missing: the IPv4 address the server listens on (e.g. \"127.0.0.1\"), or a "
                 "host with an address");
    } else if (!address_ok) {
      issues.add(line("address"), field("address"),
                 fmt::format("\"{}\" is not an IPv4 address a.b.c.d", sp.address));
    }
    if (s.has_port()) sp.port = static_cast<int>(std::min<unsigned>(s.port(), 65536));
    if (s.has_port() && (s.port() == 0 || s.port() > 65535)) {
      issues.add(line("port"), field("port"), fmt::format("{} is outside 1..65535", s.port()));
    } else if (const auto [it, fresh] = first_line_of_endpoint.emplace(
                   fmt::format("{}:{}", sp.address, sp.port), line("port"));
               !fresh && address_ok) {
      issues.add(line(s.has_port() ? "port" : "address"), field(s.has_port() ? "port" : "address"),
                 fmt::format("{}:{} is already another server's (line {})", sp.address, sp.port,
                             it->second));
    }
    sp.remote = s.remote();
    if (sp.remote) {
      if (!s.binary().empty()) {
        issues.add(line("binary"), field("binary"),
                   "a remote server is not started here: binary is only for remote: false");
      }
    } else {
      const std::string program = s.binary().empty() ? "fast-discovery-server" : s.binary();
      std::vector<std::string> tried;
      std::optional<fs::path> found;
      if (program.find('/') != std::string::npos) {
        const fs::path candidate = (base / program).lexically_normal();
        tried.push_back(candidate.string());
        if (is_executable_file(candidate)) found = candidate;
      } else {
        found = find_in_path(program, &tried);
      }
      if (found) {
        sp.binary = *found;
        sp.binary_from = program.find('/') != std::string::npos ? "deployment" : "PATH";
      } else {
        issues.add(line(s.binary().empty() ? "name" : "binary"), field("binary"),
                   fmt::format("not found or not executable: {}{}",
                               program.find('/') != std::string::npos ? tried.front()
                                                                      : program + " in PATH",
                               s.binary().empty() ? " (Debian package fastdds-tools)" : ""));
      }
    }
    plan.discovery_servers.push_back(std::move(sp));
  }
  if (!plan.discovery_servers.empty() && !plan.insecure) {
    // docs/discovery.md "Security with the server": measured on Debian's Fast DDS 2.9.1 (the
    // secure Discovery Server came with Fast DDS 2.10.0).
    issues.add(line_of(&tree, dd, "discovery_server", 0), "discovery_server",
               fmt::format("secured processes (DDS Security from {}) do not discover each other "
                           "through a Discovery Server with this Fast DDS (2.9; the secure "
                           "Discovery Server is Fast DDS 2.10 and later): run this deployment "
                           "with insecure: true or alongside-fleet --insecure (a lab or a "
                           "closed network), or use simple discovery (no discovery_server) "
                           "for a secured fleet; docs/discovery.md",
                           plan.security_from.empty() ? "nowhere" : plan.security_from));
  }
  issues.throw_if_any();
  return plan;
}

std::vector<std::string> server_command_line(const ServerPlan& server) {
  std::vector<std::string> argv{server.binary.string()};
  argv.insert(argv.end(), {"-i", std::to_string(server.id), "-l", server.address, "-p",
                           std::to_string(server.port)});
  return argv;
}

std::string discovery_server_list(const Plan& plan) {
  int last_id = -1;
  for (const ServerPlan& s : plan.discovery_servers) last_id = std::max(last_id, s.id);
  std::vector<std::string> slots(static_cast<std::size_t>(last_id + 1));
  for (const ServerPlan& s : plan.discovery_servers) {
    slots[static_cast<std::size_t>(s.id)] = fmt::format("{}:{}", s.address, s.port);
  }
  return fmt::format("{}", fmt::join(slots, ";"));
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
  std::vector<std::string> env = {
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
  // Discovery Servers: Fast DDS makes every participant of simple discovery a client of them.
  if (!plan.discovery_servers.empty()) {
    env.push_back("ROS_DISCOVERY_SERVER=" + discovery_server_list(plan));
  }
  return env;
}

const HostPlan* find_host(const Plan& plan, const std::string& name) {
  if (name.empty()) return nullptr;
  for (const HostPlan& h : plan.hosts) {
    if (h.name == name) return &h;
  }
  return nullptr;
}

void check_hosts_runnable(Plan& plan) {
  Issues issues(plan.file.string());
  // Who runs on each netns host: the processes, and the servers started here.
  std::map<std::string, std::vector<std::string>> users;
  for (const ProcessPlan& p : plan.processes) {
    if (const HostPlan* h = find_host(plan, p.host); h != nullptr && !h->netns.empty()) {
      users[h->name].push_back(p.name);
    }
  }
  for (const ServerPlan& s : plan.discovery_servers) {
    if (const HostPlan* h = find_host(plan, s.host);
        h != nullptr && !h->netns.empty() && !s.remote) {
      users[h->name].push_back(s.name);
    }
  }
  if (users.empty()) return;
  int netns_hosts = 0;
  for (const HostPlan& h : plan.hosts) netns_hosts += h.netns.empty() ? 0 : 1;
  for (const HostPlan& h : plan.hosts) {
    const auto it = users.find(h.name);
    if (it == users.end()) continue;
    const fs::path ns_file = fs::path("/run/netns") / h.netns;
    std::error_code ec;
    if (!fs::exists(ns_file, ec)) {
      issues.add(h.line, fmt::format("host[{}].netns", h.index),
                 fmt::format("network namespace \"{}\" of host \"{}\" (for {}) does not exist on "
                             "this machine (no {}): create the lab's namespaces with `sudo "
                             "deploy/hosts/netns.sh up {}` (alongside-h1..), or this one with "
                             "`sudo ip netns add {}` and a link to the others (docs/hosts.md)",
                             h.netns, h.name, fmt::join(it->second, ", "), ns_file.string(),
                             std::max(netns_hosts, 1), h.netns));
    }
  }
  if (::geteuid() != 0) {
    const auto& [host, names] = *users.begin();
    issues.add(find_host(plan, host)->line,
               fmt::format("host[{}].netns", find_host(plan, host)->index),
               fmt::format("processes on netns hosts ({} on \"{}\"{}) are started with `ip netns "
                           "exec`, which needs root: run alongside-fleet as root (sudo), or "
                           "deploy on real hosts with --emit-systemd (docs/hosts.md)",
                           fmt::join(names, ", "), host, users.size() > 1 ? ", ..." : ""));
  }
  std::vector<std::string> tried;
  std::optional<fs::path> ip = find_in_path("ip", &tried);
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (!ip && is_executable_file(p)) ip = fs::path(p);
  }
  if (!ip) {
    issues.add(0, "host",
               "`ip` (iproute2) not found in PATH nor /usr/sbin, /sbin: needed for "
               "netns hosts (Debian package iproute2)");
  } else {
    plan.ip_binary = *ip;
  }
  issues.throw_if_any();
}

std::vector<std::string> on_host(const Plan& plan, const std::string& host,
                                 std::vector<std::string> argv) {
  const HostPlan* h = find_host(plan, host);
  if (h == nullptr || h->netns.empty()) return argv;
  std::vector<std::string> wrapped{
      plan.ip_binary.empty() ? std::string("ip") : plan.ip_binary.string(), "netns", "exec",
      h->netns};
  wrapped.insert(wrapped.end(), std::make_move_iterator(argv.begin()),
                 std::make_move_iterator(argv.end()));
  return wrapped;
}

namespace {

/// A value a systemd unit's `$VAR` can split back into `args` (white space only: systemd
/// neither unquotes nor unescapes what a variable expands to): "" if one cannot.
std::optional<std::string> split_value(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a.empty() || a.find_first_of(" \t\n\r\"'\\$%") != std::string::npos) {
      return std::nullopt;
    }
  }
  return fmt::format("{}", fmt::join(args, " "));
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

bool has_template(ProcessKind k) {
  return k == ProcessKind::kLeader || k == ProcessKind::kVessel || k == ProcessKind::kFollower ||
         k == ProcessKind::kMonitor;
}

/// The hardening of deploy/systemd's templates, for the units written without a template.
constexpr const char* kServiceHardening = R"(User=alongside
Group=alongside
RemoveIPC=no
ReadWritePaths=/dev/shm
NoNewPrivileges=yes
ProtectSystem=strict
ProtectHome=yes
PrivateTmp=yes
ProtectKernelTunables=yes
ProtectKernelModules=yes
ProtectKernelLogs=yes
ProtectControlGroups=yes
ProtectClock=yes
ProtectHostname=yes
ProtectProc=invisible
RestrictNamespaces=yes
RestrictRealtime=yes
RestrictSUIDSGID=yes
LockPersonality=yes
CapabilityBoundingSet=
AmbientCapabilities=
RestrictAddressFamilies=AF_INET AF_INET6 AF_UNIX AF_NETLINK
SystemCallArchitectures=native
SystemCallFilter=@system-service
UMask=0007
)";

}  // namespace

std::vector<EmittedFile> systemd_files(const Plan& plan, const fs::path& templates_dir,
                                       const std::string& only_host) {
  Issues issues(plan.file.string());
  if (!only_host.empty() && only_host != kLocalHostDir && find_host(plan, only_host) == nullptr) {
    std::vector<std::string> names;
    for (const HostPlan& h : plan.hosts) names.push_back(h.name);
    issues.add(0, "--host",
               fmt::format("unknown host \"{}\" (hosts: {}{})", only_host, fmt::join(names, ", "),
                           names.empty() ? kLocalHostDir : std::string(", ") + kLocalHostDir));
    issues.throw_if_any();
  }
  const std::string servers = discovery_server_list(plan);
  const std::string origin_args =
      (plan.origin_lat_deg ? fmt::format("--origin-lat-deg {}", *plan.origin_lat_deg) : "") +
      (plan.origin_lat_deg && plan.origin_lon_deg ? " " : "") +
      (plan.origin_lon_deg ? fmt::format("--origin-lon-deg {}", *plan.origin_lon_deg) : "");
  auto dir_of = [](const std::string& host) { return host.empty() ? kLocalHostDir : host; };
  auto wanted = [&](const std::string& host) {
    return only_host.empty() || only_host == dir_of(host);
  };
  auto header = [&](const std::string& what, const std::string& host) {
    return fmt::format(
        "# Written by alongside-fleet --emit-systemd from {} (docs/hosts.md): {}, host {}.\n"
        "# Install as /etc/alongside/<instance>.env (install.sh does).\n",
        plan.file.string(), what, dir_of(host));
  };
  auto common_env = [&](const ProcessPlan& p) {
    std::string env = fmt::format(
        "ALONGSIDE_DOMAIN={}\nALONGSIDE_PROFILES={}\nALONGSIDE_TIME_SCALE={}\n"
        "ALONGSIDE_DURATION_S={}\nALONGSIDE_LOG_LEVEL={}\n",
        plan.domain, plan.profiles.string(), format_number(plan.time_scale),
        format_number(plan.duration_s), p.log_level);
    if (plan.insecure) {
      env +=
          "# NOT SECURED (the deployment's insecure: true): labs and closed networks only.\n"
          "ALONGSIDE_INSECURE=1\nALONGSIDE_SECURITY_DIR=\n";
    } else {
      env += fmt::format("ALONGSIDE_INSECURE=0\nALONGSIDE_SECURITY_DIR={}\nALONGSIDE_IDENTITY={}\n",
                         plan.security_dir.string(), p.identity);
    }
    if (!servers.empty()) {
      env +=
          "# Every process is a client of these Discovery Servers (docs/discovery.md).\n"
          "ROS_DISCOVERY_SERVER=" +
          servers + "\n";
    }
    return env;
  };

  std::map<std::string, std::vector<EmittedFile>> per_host;
  std::map<std::string, std::vector<std::string>> enables;              // unit names, servers first
  std::map<std::string, std::map<std::string, std::string>> templates;  // file name -> text
  const bool bad_name = !std::regex_match(plan.name, std::regex("[A-Za-z0-9_.-]+"));
  if (bad_name) {
    issues.add(0, "name",
               fmt::format("\"{}\" cannot name a systemd instance ([A-Za-z0-9_.-]+)", plan.name));
  }

  // Discovery Servers: remote ones with no host run elsewhere, by hand.
  for (std::size_t i = 0; i < plan.discovery_servers.size(); ++i) {
    const ServerPlan& s = plan.discovery_servers[i];
    if ((s.remote && s.host.empty()) || !wanted(s.host)) continue;
    const std::string host = dir_of(s.host);
    const std::string instance = plan.name + "-" + s.name;
    const std::string binary =
        s.binary.empty() ? std::string("/usr/bin/fast-discovery-server") : s.binary.string();
    const std::string unit_file = "alongside-discovery-server@.service";
    templates[host][unit_file] = fmt::format(
        R"(# Written by alongside-fleet --emit-systemd (docs/hosts.md): a Fast DDS Discovery Server
# of deployment instance %i (there is no template for it in deploy/systemd).
#   systemctl enable --now alongside-discovery-server@<deployment>-<server>
# reads /etc/alongside/%i.env: ALONGSIDE_DS_ID, ALONGSIDE_DS_ADDRESS, ALONGSIDE_DS_PORT.
[Unit]
Description=Fast DDS Discovery Server (Alongside), instance %i
Wants=network-online.target
After=network-online.target
StartLimitIntervalSec=300
StartLimitBurst=5

[Service]
Type=exec
EnvironmentFile=/etc/alongside/%i.env
# -i id -l address -p port, what alongside-fleet runs (and what `fastdds discovery` runs).
ExecStart={} -i ${{ALONGSIDE_DS_ID}} -l ${{ALONGSIDE_DS_ADDRESS}} -p ${{ALONGSIDE_DS_PORT}}
Restart=on-failure
RestartSec=5
# SIGINT is the server's own clean stop.
KillSignal=SIGINT
KillMode=mixed
TimeoutStopSec=15
{}
[Install]
WantedBy=multi-user.target
)",
        binary, kServiceHardening);
    per_host[host].push_back(
        {fs::path(host) / "env" / (instance + ".env"),
         header(fmt::format("Discovery Server {} (id {})", s.name, s.id), s.host) +
             fmt::format("ALONGSIDE_DS_ID={}\nALONGSIDE_DS_ADDRESS={}\nALONGSIDE_DS_PORT={}\n",
                         s.id, s.address, s.port)});
    enables[host].push_back("alongside-discovery-server@" + instance + ".service");
  }

  for (std::size_t i = 0; i < plan.processes.size(); ++i) {
    const ProcessPlan& p = plan.processes[i];
    if (!wanted(p.host)) continue;
    const std::string host = dir_of(p.host);
    const std::string instance = plan.name + "-" + p.name;
    const std::string field = fmt::format("process[{}]", i);
    if (!has_template(p.kind)) {
      // No template: a unit of its own with the launcher's command line (no shared epoch).
      std::vector<std::string> argv = command_line(plan, p, 0);
      for (std::size_t k = 0; k + 1 < argv.size(); ++k) {
        if (argv[k] == "--epoch-unix-ns") {
          argv.erase(argv.begin() + static_cast<long>(k), argv.begin() + static_cast<long>(k) + 2);
          break;
        }
      }
      const std::string unit = "alongside-" + instance + ".service";
      std::string environment;
      for (const std::string& e : fleet_environment(plan, p, 0, "/var/lib/alongside")) {
        if (e.rfind("ALONGSIDE_EPOCH_UNIX_NS=", 0) == 0) continue;
        if (e.find_first_of("\"\\\n") != std::string::npos) {
          issues.add(0, field, fmt::format("environment value {} cannot go into a unit", e));
        }
        environment += "Environment=\"" + e + "\"\n";
      }
      for (const std::string& a : argv) {
        if (a.find_first_of("%\n") != std::string::npos) {
          issues.add(0, field + ".args", fmt::format("\"{}\": '%' or a newline in a unit", a));
        }
      }
      templates[host][unit] = fmt::format(
          R"(# Written by alongside-fleet --emit-systemd from {} (docs/hosts.md): process {}
# (kind {}, no template in deploy/systemd), host {}.
[Unit]
Description=Alongside {} ({}), deployment {}
Wants=network-online.target
After=network-online.target
StartLimitIntervalSec=300
StartLimitBurst=5

[Service]
Type=exec
{}ExecStart={}
Restart=on-failure
RestartSec=5
KillSignal=SIGTERM
KillMode=mixed
TimeoutStopSec=15
StateDirectory=alongside
WorkingDirectory=/var/lib/alongside
{}
[Install]
WantedBy=multi-user.target
)",
          plan.file.string(), p.name, kind_name(p.kind), host, p.name, kind_name(p.kind), plan.name,
          environment, shell_quoted(argv), kServiceHardening);
      enables[host].push_back(unit);
      continue;
    }
    const std::string kind = kind_name(p.kind);
    const std::string unit_file = "alongside-" + kind + "@.service";
    if (templates[host].count(unit_file) == 0) {
      std::ifstream in(templates_dir / unit_file);
      if (!in) {
        issues.add(0, field + ".kind",
                   fmt::format("no systemd template {} (from deploy/systemd; --systemd-templates)",
                               (templates_dir / unit_file).string()));
        continue;
      }
      std::stringstream text;
      text << in.rdbuf();
      templates[host][unit_file] = text.str();
    }
    // The kind's own arguments: the monitor's template passes no --config, so its scenario
    // goes with them; --set overrides always do.
    std::vector<std::string> kind_args;
    if (p.kind == ProcessKind::kMonitor && !p.config.empty()) {
      kind_args.insert(kind_args.end(), {"--config", p.config});
    }
    for (const auto& o : p.overrides) kind_args.insert(kind_args.end(), {"--set", o});
    kind_args.insert(kind_args.end(), p.args.begin(), p.args.end());
    const std::optional<std::string> kind_value = split_value(kind_args);
    if (!kind_value) {
      issues.add(0, field + ".args",
                 fmt::format("{}: an argument with white space, a quote, '\\', '$' or '%' (or an "
                             "empty one) cannot pass through the unit's ${}_ARGS",
                             shell_quoted(kind_args), upper(kind)));
    }
    std::string env =
        header(fmt::format("process {} (kind {})", p.name, kind), p.host) + common_env(p);
    if (p.kind != ProcessKind::kMonitor) {
      // The template passes --config ${ALONGSIDE_CONFIG}; the process's own default otherwise.
      env += fmt::format("ALONGSIDE_CONFIG={}\n", p.config.empty() ? "t5.1" : p.config);
    }
    env += fmt::format(
        "# No shared epoch: each process starts its clock when it starts (real hosts: time "
        "scale 1,\n# or a shared --epoch-unix-ns here, with the clocks synchronized).\n"
        "ALONGSIDE_EXTRA_ARGS={}\nALONGSIDE_{}_ARGS={}\n",
        origin_args, upper(kind), kind_value.value_or(""));
    per_host[host].push_back({fs::path(host) / "env" / (instance + ".env"), env});
    enables[host].push_back("alongside-" + kind + "@" + instance + ".service");
  }
  issues.throw_if_any();

  std::vector<EmittedFile> files;
  for (auto& [host, units] : templates) {
    for (auto& [name, text] : units) files.push_back({fs::path(host) / name, text});
  }
  for (auto& [host, envs] : per_host) {
    for (auto& f : envs) files.push_back(std::move(f));
  }
  for (const auto& [host, units] : enables) {
    std::string script = fmt::format(
        R"SH(#!/bin/sh
# Written by alongside-fleet --emit-systemd from {} (docs/hosts.md):
# installs and starts deployment {} on host {}. Run as root on that host, from this directory,
# after installing the binaries (/usr/local/bin) and the user (deploy/systemd/
# alongside-sysusers.conf, systemd-sysusers).
set -eu
cd "$(dirname "$0")"
install -d -m 0755 /etc/alongside
install -m 0640 env/*.env /etc/alongside/
install -m 0644 ./*.service /etc/systemd/system/
systemctl daemon-reload
)SH",
        plan.file.string(), plan.name, host);
    for (const std::string& u : units) script += "systemctl enable --now " + u + "\n";
    files.push_back({fs::path(host) / "install.sh", script, true});
  }
  return files;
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
