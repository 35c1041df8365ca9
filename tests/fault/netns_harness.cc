#include "tests/fault/netns_harness.h"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace alongside::fault {
namespace {

using namespace std::chrono_literals;

std::string slurp(const std::filesystem::path& p, std::uintmax_t from = 0) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  in.seekg(static_cast<std::streamoff>(from));
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string joined(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

int decode_status(int status) {
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

bool pid_alive(long pid) {
  return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
}

/// Names in `ip netns list` (first word of each line).
std::vector<std::string> netns_names() {
  std::vector<std::string> names;
  std::istringstream in(run_checked({"ip", "netns", "list"}));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string name;
    if (words >> name) names.push_back(name);
  }
  return names;
}

/// Root-namespace link names (`ip -o link show`), without the "@peer" suffix.
std::vector<std::string> root_links() {
  std::vector<std::string> names;
  std::istringstream in(run_checked({"ip", "-o", "link", "show"}));
  std::string line;
  static const std::regex re(R"(^\d+:\s+([^:@\s]+))");
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, re)) names.push_back(m[1]);
  }
  return names;
}

/// Root-namespace nft tables as "family name".
std::vector<std::string> root_tables() {
  std::vector<std::string> tables;
  std::istringstream in(run_checked({"nft", "list", "tables"}));
  std::string word, family, name;
  while (in >> word >> family >> name) tables.push_back(family + " " + name);
  return tables;
}

/// The pid in a harness name "<prefix><pid>n...", or -1.
long owner_pid(const std::string& name, const std::string& prefix) {
  if (name.rfind(prefix, 0) != 0) return -1;
  std::size_t i = prefix.size();
  long pid = 0;
  bool digits = false;
  while (i < name.size() && name[i] >= '0' && name[i] <= '9') {
    pid = pid * 10 + (name[i] - '0');
    ++i;
    digits = true;
  }
  if (!digits || i >= name.size() || name[i] != 'n') return -1;
  return pid;
}

}  // namespace

CommandResult run_command(const std::vector<std::string>& argv) {
  if (argv.empty()) throw std::runtime_error("run_command: empty argv");
  char out_tmpl[] = "/tmp/alongside-fault-cmd-out-XXXXXX";
  char err_tmpl[] = "/tmp/alongside-fault-cmd-err-XXXXXX";
  const int out_fd = ::mkstemp(out_tmpl);
  const int err_fd = ::mkstemp(err_tmpl);
  if (out_fd < 0 || err_fd < 0) throw std::runtime_error("run_command: mkstemp failed");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, out_fd, 1);
  posix_spawn_file_actions_adddup2(&fa, err_fd, 2);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(out_fd);
  ::close(err_fd);
  CommandResult r;
  if (rc == 0) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    r.exit_code = decode_status(status);
  }
  r.out = slurp(out_tmpl);
  r.err = slurp(err_tmpl);
  ::unlink(out_tmpl);
  ::unlink(err_tmpl);
  if (rc != 0) {
    throw std::runtime_error("cannot start '" + joined(argv) + "': " + std::strerror(rc));
  }
  return r;
}

std::string run_checked(const std::vector<std::string>& argv) {
  CommandResult r = run_command(argv);
  if (r.exit_code != 0) {
    throw std::runtime_error("'" + joined(argv) + "' exited " + std::to_string(r.exit_code) + ": " +
                             r.err);
  }
  return r.out;
}

std::optional<std::string> unavailable_reason() {
  if (::geteuid() != 0) return "not root: network namespaces and nftables need CAP_SYS_ADMIN";
  try {
    if (run_command({"ip", "netns", "list"}).exit_code != 0) return "`ip netns list` fails";
  } catch (const std::exception& e) {
    return std::string("no iproute2 `ip`: ") + e.what();
  }
  try {
    if (run_command({"nft", "--version"}).exit_code != 0) return "`nft --version` fails";
  } catch (const std::exception& e) {
    return std::string("no nftables `nft` (apt-get install nftables): ") + e.what();
  }
  return std::nullopt;
}

std::vector<std::string> sweep_leftovers() {
  std::vector<std::string> removed;
  for (const std::string& ns : netns_names()) {
    const long pid = owner_pid(ns, kNetnsPrefix);
    if (pid < 0 || pid_alive(pid)) continue;
    if (run_command({"ip", "netns", "delete", ns}).exit_code == 0) removed.push_back(ns);
  }
  for (const std::string& link : root_links()) {
    const long pid = owner_pid(link, "alp");  // never created by the harness; belt and braces
    if (pid < 0 || pid_alive(pid)) continue;
    if (run_command({"ip", "link", "delete", link}).exit_code == 0) removed.push_back(link);
  }
  for (const std::string& t : root_tables()) {
    const std::string name = t.substr(t.find(' ') + 1);
    const long pid = owner_pid(name, kTablePrefix);
    if (pid < 0 || pid_alive(pid)) continue;
    const std::string family = t.substr(0, t.find(' '));
    if (run_command({"nft", "delete", "table", family, name}).exit_code == 0) {
      removed.push_back("nft " + t);
    }
  }
  return removed;
}

std::vector<std::string> leftovers(const std::string& test_id) {
  const std::string ns_prefix = test_id.empty() ? kNetnsPrefix : "alongside-" + test_id + "-";
  const std::string table_prefix = test_id.empty() ? kTablePrefix : "alongside_" + test_id + "_";
  std::vector<std::string> out;
  for (const std::string& ns : netns_names()) {
    if (ns.rfind(ns_prefix, 0) == 0) out.push_back("netns " + ns);
  }
  for (const std::string& link : root_links()) {
    if (link.rfind("p-", 0) == 0 || link.rfind("alp", 0) == 0) out.push_back("link " + link);
  }
  for (const std::string& t : root_tables()) {
    if (t.find(table_prefix) != std::string::npos) out.push_back("nft table " + t);
  }
  return out;
}

std::string new_test_id() {
  static std::atomic<int> seq{0};
  return "p" + std::to_string(::getpid()) + "n" + std::to_string(++seq);
}

// ---- Host ------------------------------------------------------------------------------------

Host::Host(std::string netns, std::string address)
    : netns_(std::move(netns)), address_(std::move(address)) {
  run_checked({"ip", "netns", "add", netns_});
  try {
    run_checked({"ip", "-n", netns_, "link", "set", "lo", "up"});
  } catch (...) {
    run_command({"ip", "netns", "delete", netns_});
    throw;
  }
}

Host::~Host() {
  try {
    run_command({"ip", "netns", "delete", netns_});
  } catch (...) {
  }
}

// ---- Link ------------------------------------------------------------------------------------

Link::Link(std::string switch_netns, std::string port)
    : switch_netns_(std::move(switch_netns)), port_(std::move(port)) {}

Link::~Link() {
  try {
    run_command({"ip", "-n", switch_netns_, "link", "delete", port_});
  } catch (...) {
  }
}

void Link::cut() {
  run_checked({"ip", "-n", switch_netns_, "link", "set", port_, "down"});
  cut_ = true;
}

void Link::restore() {
  run_checked({"ip", "-n", switch_netns_, "link", "set", port_, "up"});
  cut_ = false;
}

// ---- Drop ------------------------------------------------------------------------------------

Drop::Drop(std::string netns, std::string table, Direction direction, int percent)
    : netns_(std::move(netns)), table_(std::move(table)) {
  if (percent < 0 || percent > 100) throw std::invalid_argument("drop percent outside 0..100");
  const bool out = direction == Direction::kOut;
  const std::string hook = out ? "output" : "input";
  const std::string dev = out ? "oifname \"eth0\"" : "iifname \"eth0\"";
  // One nft script: table, chain, a counting rule, the random drop with its own counter.
  const std::string script = "add table inet " + table_ + "\n" + "add chain inet " + table_ +
                             " c { type filter hook " + hook + " priority 0; policy accept; }\n" +
                             "add rule inet " + table_ + " c " + dev +
                             " meta l4proto udp counter comment \"seen\"\n" + "add rule inet " +
                             table_ + " c " + dev + " meta l4proto udp numgen random mod 100 < " +
                             std::to_string(percent) + " counter drop comment \"dropped\"\n";
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("alongside-fault-" + table_ + ".nft");
  {
    std::ofstream f(file);
    f << script;
  }
  try {
    run_checked({"ip", "netns", "exec", netns_, "nft", "-f", file.string()});
  } catch (...) {
    std::filesystem::remove(file);
    run_command({"ip", "netns", "exec", netns_, "nft", "delete", "table", "inet", table_});
    throw;
  }
  std::filesystem::remove(file);
}

Drop::Drop(Drop&& other) noexcept
    : netns_(std::move(other.netns_)), table_(std::move(other.table_)) {
  other.table_.clear();
}

Drop::~Drop() {
  if (table_.empty()) return;
  try {
    run_command({"ip", "netns", "exec", netns_, "nft", "delete", "table", "inet", table_});
  } catch (...) {
  }
}

DropCounters Drop::counters() const {
  const std::string text =
      run_checked({"ip", "netns", "exec", netns_, "nft", "list", "table", "inet", table_});
  static const std::regex re(R"(counter packets (\d+) bytes \d+(?: drop)? comment \"(\w+)\")");
  DropCounters c;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    const std::uint64_t n = std::stoull((*it)[1]);
    if ((*it)[2] == "seen") c.seen = n;
    if ((*it)[2] == "dropped") c.dropped = n;
  }
  return c;
}

// ---- Network ---------------------------------------------------------------------------------

Network::Network(const std::string& label) : test_id_(new_test_id()) {
  (void)label;
  swept_ = sweep_leftovers();
  switch_netns_ = "alongside-" + test_id_ + "-switch";
  run_checked({"ip", "netns", "add", switch_netns_});
  switch_created_ = true;
  try {
    run_checked({"ip", "-n", switch_netns_, "link", "set", "lo", "up"});
    run_checked({"ip", "-n", switch_netns_, "link", "add", "br0", "type", "bridge",
                 "mcast_snooping", "0", "stp_state", "0", "forward_delay", "0"});
    run_checked({"ip", "-n", switch_netns_, "link", "set", "br0", "up"});
  } catch (...) {
    run_command({"ip", "netns", "delete", switch_netns_});
    switch_created_ = false;
    throw;
  }
}

Network::~Network() {
  for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
    links_.erase(*it);
    hosts_.erase(*it);
  }
  if (switch_created_) {
    try {
      run_command({"ip", "netns", "delete", switch_netns_});
    } catch (...) {
    }
  }
}

Host& Network::add_host(const std::string& name) {
  static const std::regex ok("[a-z][a-z0-9]{0,12}");
  if (!std::regex_match(name, ok)) throw std::invalid_argument("bad host name '" + name + "'");
  if (hosts_.count(name) != 0) throw std::invalid_argument("host '" + name + "' exists");
  const std::string address = "10.77.0." + std::to_string(order_.size() + 2);
  auto host = std::make_unique<Host>("alongside-" + test_id_ + "-" + name, address);
  const std::string port = "p-" + name;
  // The pair is created with each end directly in its namespace: nothing in the root one.
  run_checked({"ip", "link", "add", "eth0", "netns", host->netns(), "type", "veth", "peer", "name",
               port, "netns", switch_netns_});
  auto link = std::make_unique<Link>(switch_netns_, port);
  run_checked({"ip", "-n", switch_netns_, "link", "set", port, "master", "br0"});
  run_checked({"ip", "-n", switch_netns_, "link", "set", port, "up"});
  run_checked({"ip", "-n", host->netns(), "addr", "add", address + "/24", "dev", "eth0"});
  run_checked({"ip", "-n", host->netns(), "link", "set", "eth0", "up"});
  // SPDP multicast (239.255.0.1) leaves by eth0 even without a default route.
  run_checked({"ip", "-n", host->netns(), "route", "add", "224.0.0.0/4", "dev", "eth0"});
  // Static ARP between every pair of hosts: the kernel's neighbour timers run on the wall clock
  // (retransmit 1 s, first probe after 5 s), which at time scale 10 would turn a 0.2 s cut into
  // 10 scenario s of silence after the restore; the faults here are the cable's, not ARP's.
  const std::string link_text =
      run_checked({"ip", "-n", host->netns(), "-o", "link", "show", "eth0"});
  static const std::regex mac_re(R"(link/ether ([0-9a-f:]{17}))");
  std::smatch m;
  if (!std::regex_search(link_text, m, mac_re)) {
    throw std::runtime_error("no MAC address of eth0 in " + host->netns() + ": " + link_text);
  }
  const std::string mac = m[1];
  for (const auto& [other_name, other] : hosts_) {
    run_checked({"ip", "-n", host->netns(), "neigh", "replace", other->address(), "lladdr",
                 macs_[other_name], "dev", "eth0", "nud", "permanent"});
    run_checked({"ip", "-n", other->netns(), "neigh", "replace", address, "lladdr", mac, "dev",
                 "eth0", "nud", "permanent"});
  }
  macs_[name] = mac;
  order_.push_back(name);
  Host& ref = *host;
  hosts_[name] = std::move(host);
  links_[name] = std::move(link);
  return ref;
}

Host& Network::host(const std::string& name) {
  auto it = hosts_.find(name);
  if (it == hosts_.end()) throw std::invalid_argument("no host '" + name + "'");
  return *it->second;
}

Link& Network::link(const std::string& host_name) {
  auto it = links_.find(host_name);
  if (it == links_.end()) throw std::invalid_argument("no link to host '" + host_name + "'");
  return *it->second;
}

Drop Network::drop(const std::string& host_name, Direction direction, int percent) {
  const Host& h = host(host_name);
  const std::string table = "alongside_" + test_id_ + "_" + host_name + "_" +
                            (direction == Direction::kOut ? "out" : "in");
  return Drop(h.netns(), table, direction, percent);
}

// ---- ProcessInNetns --------------------------------------------------------------------------

ProcessInNetns::ProcessInNetns(const Host& host, std::vector<std::string> argv,
                               std::filesystem::path dir)
    : netns_(host.netns()),
      argv_(std::move(argv)),
      out_(dir / "stdout.txt"),
      err_(dir / "stderr.txt") {
  std::filesystem::create_directories(dir);
  std::filesystem::remove(out_);
  std::filesystem::remove(err_);
  spawn();
}

ProcessInNetns::~ProcessInNetns() {
  if (pid_ > 0 && !exit_code_) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
}

void ProcessInNetns::spawn() {
  if (argv_.empty()) throw std::invalid_argument("ProcessInNetns: empty argv");
  const std::string ns_path = "/run/netns/" + netns_;
  // Everything the child needs is prepared before fork: after it only async-signal-safe calls.
  std::vector<char*> args;
  for (auto& a : argv_) args.push_back(a.data());
  args.push_back(nullptr);
  const int ns_fd = ::open(ns_path.c_str(), O_RDONLY | O_CLOEXEC);
  if (ns_fd < 0) throw std::runtime_error("cannot open " + ns_path + ": " + std::strerror(errno));
  const int out_fd = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  const int err_fd = ::open(err_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (out_fd < 0 || err_fd < 0 || null_fd < 0) {
    ::close(ns_fd);
    throw std::runtime_error("cannot open the output files in " + out_.parent_path().string());
  }
  std::error_code ec;
  current_err_offset_ = std::filesystem::file_size(err_, ec);
  if (ec) current_err_offset_ = 0;
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    if (::setns(ns_fd, CLONE_NEWNET) != 0) ::_exit(126);
    ::dup2(null_fd, 0);
    ::dup2(out_fd, 1);
    ::dup2(err_fd, 2);
    ::execve(args[0], args.data(), environ);
    ::_exit(127);
  }
  ::close(ns_fd);
  ::close(out_fd);
  ::close(err_fd);
  ::close(null_fd);
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  pid_ = pid;
  exit_code_.reset();
  ++starts_;
}

void ProcessInNetns::signal(int sig) const {
  if (pid_ > 0 && !exit_code_) ::kill(pid_, sig);
}
void ProcessInNetns::freeze() const { signal(SIGSTOP); }
void ProcessInNetns::thaw() const { signal(SIGCONT); }

int ProcessInNetns::kill() {
  signal(SIGKILL);
  const std::optional<int> code = wait(10s);
  if (!code) throw std::runtime_error("process " + argv_[0] + " survived SIGKILL for 10 s");
  return *code;
}

void ProcessInNetns::restart() {
  if (!exit_code_) throw std::logic_error("restart() of a running process: wait() first");
  {
    std::ofstream err(err_, std::ios::app);
    err << "=== fault harness: restart " << starts_ << " (previous exit " << *exit_code_
        << ") ===\n";
  }
  spawn();
}

std::optional<int> ProcessInNetns::wait(std::chrono::milliseconds deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (!exit_code_) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = decode_status(status);
      break;
    }
    if (std::chrono::steady_clock::now() > end) return std::nullopt;
    std::this_thread::sleep_for(5ms);
  }
  return exit_code_;
}

bool ProcessInNetns::running() { return !wait(0ms).has_value(); }

std::string ProcessInNetns::stdout_text() const { return slurp(out_); }
std::string ProcessInNetns::stderr_text() const { return slurp(err_); }
std::string ProcessInNetns::current_stderr_text() const { return slurp(err_, current_err_offset_); }

}  // namespace alongside::fault
