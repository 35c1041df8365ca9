// alongside-fleet as an operator runs it: the real launcher starting the real leader, vessel and
// follower on a test-unique DDS domain from a deployment file written here. Every wait has a
// deadline and waits on a line in a log file or the launcher's stderr; nothing sleeps and hopes.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::vector<std::string> kShips = {"leader", "vessel", "follower"};

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "fleet_process_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// A DDS domain no other test process holds while this one runs (tests/common/test_domain.h).
int test_domain() { return testing::test_domain(); }

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool wait_for_file_text(const fs::path& p, const std::string& text,
                        std::chrono::milliseconds deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (std::chrono::steady_clock::now() < end) {
    if (slurp(p).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

/// A deployment of leader, vessel and follower on t3.3, with `extra` top-level fields.
fs::path write_deployment(const fs::path& dir, double duration_s, const std::string& extra = "") {
  const fs::path file = dir / "small.pbtxt";
  std::ofstream(file) << "# written by fleet_process_test\n"
                      << "domain: " << test_domain() << "\n"
                      << "time_scale: 10\n"
                      << "duration_s: " << duration_s << "\n"
                      << "start_delay_s: 1\n"
                      << "stop_timeout_s: 10\n"
                      << "profiles: \"" << ALONGSIDE_PROFILES_FILE << "\"\n"
                      << extra << "process { name: \"leader\" kind: LEADER config: \"t3.3\" }\n"
                      << "process { name: \"vessel\" kind: VESSEL config: \"t3.3\" }\n"
                      << "process { name: \"follower\" kind: FOLLOWER config: \"t3.3\" }\n";
  return file;
}

/// The launcher; stopped with SIGTERM (and waited for) if a test leaves it running, so that no
/// fleet outlives a failed test.
class Fleet {
 public:
  Fleet(std::vector<std::string> args, const fs::path& dir) : process_(with_bin(args), dir) {}
  ~Fleet() {
    if (!code_) {
      process_.signal(SIGTERM);
      process_.wait(30s);
    }
  }
  std::optional<int> wait(std::chrono::milliseconds deadline) {
    code_ = process_.wait(deadline);
    return code_;
  }
  testing::Process& process() { return process_; }
  std::string err() const { return process_.stderr_text(); }

  /// The pid in "started name=<name> pid=N", once the launcher has logged it.
  std::optional<pid_t> pid_of(const std::string& name) {
    const std::string marker = "started name=" + name + " pid=";
    if (!process_.wait_for_stderr(marker, 20s)) return std::nullopt;
    const std::string text = err();
    std::smatch m;
    if (!std::regex_search(text, m, std::regex(marker + "([0-9]+)"))) return std::nullopt;
    return static_cast<pid_t>(std::stol(m[1]));
  }

 private:
  static std::vector<std::string> with_bin(std::vector<std::string> args) {
    args.insert(args.begin(), ALONGSIDE_FLEET_BIN);
    return args;
  }
  testing::Process process_;
  std::optional<int> code_;
};

/// Waits until every ship's log shows its loop running ("status t_s=", after its signal
/// handler is in place).
void wait_until_running(const fs::path& log_dir, Fleet& fleet) {
  for (const auto& name : kShips) {
    ASSERT_TRUE(wait_for_file_text(log_dir / (name + ".log"), "status t_s=", 30s))
        << name << " never ran\n"
        << fleet.err();
  }
}

TEST(FleetProcess, RunsASmallDeploymentToTheEndAndFilesEveryLog) {
  const fs::path dir = scratch("run");
  const fs::path log_dir = dir / "logs";
  Fleet fleet({write_deployment(dir, 20).string(), "--log-dir", log_dir.string()}, dir / "out");
  const std::optional<int> code = fleet.wait(90s);
  ASSERT_TRUE(code.has_value()) << "no exit within 90 s\n" << fleet.err();
  EXPECT_EQ(*code, 0) << fleet.err();
  const std::string err = fleet.err();
  for (const auto& name : kShips) {
    SCOPED_TRACE(name);
    const std::string log = slurp(log_dir / (name + ".log"));
    EXPECT_NE(log.find("alongside-" + name + ": start config=t3.3"), std::string::npos) << log;
    EXPECT_NE(log.find("stopped reason=duration"), std::string::npos) << log;
    EXPECT_NE(err.find("started name=" + name + " pid="), std::string::npos);
    EXPECT_NE(err.find("binary_from=build-tree"), std::string::npos);
    EXPECT_TRUE(std::regex_search(
        err, std::regex("summary name=" + name + " pid=[0-9]+ code=0 runtime_s=[0-9.]+ result=ok")))
        << err;
  }
  EXPECT_NE(err.find("[leader] "), std::string::npos) << err;
  EXPECT_NE(err.find("[follower] "), std::string::npos) << err;
  EXPECT_NE(err.find("fleet stopped reason=finished exit_code=0 logs=" + log_dir.string()),
            std::string::npos)
      << err;
  EXPECT_TRUE(fs::exists(log_dir / "fleet.log"));
  EXPECT_NE(slurp(log_dir / "fleet.log").find("summary name=leader"), std::string::npos);
  // Every process got the one epoch.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(err, m, std::regex("epoch_unix_ns=([0-9]+)")));
  for (const auto& name : kShips) {
    EXPECT_TRUE(std::regex_search(
        err, std::regex("started name=" + name + " .*--epoch-unix-ns " + m[1].str())))
        << name;
  }
}

TEST(FleetProcess, SigintStopsEveryChildAndExitsZero) {
  const fs::path dir = scratch("sigint");
  const fs::path log_dir = dir / "logs";
  Fleet fleet({write_deployment(dir, 0).string(), "--log-dir", log_dir.string()}, dir / "out");
  wait_until_running(log_dir, fleet);
  fleet.process().signal(SIGINT);
  const std::optional<int> code = fleet.wait(30s);
  ASSERT_TRUE(code.has_value()) << "no exit within 30 s of SIGINT\n" << fleet.err();
  EXPECT_EQ(*code, 0) << fleet.err();
  const std::string err = fleet.err();
  EXPECT_NE(err.find("stopping reason=signal running=3"), std::string::npos) << err;
  for (const auto& name : kShips) {
    SCOPED_TRACE(name);
    EXPECT_NE(slurp(log_dir / (name + ".log")).find("stopped reason=signal"), std::string::npos);
    EXPECT_TRUE(std::regex_search(
        err, std::regex("summary name=" + name + " pid=[0-9]+ code=0 .*result=stopped")))
        << err;
  }
}

TEST(FleetProcess, ADeadChildIsReportedAndTheOthersKeepRunningUntilSigint) {
  const fs::path dir = scratch("death");
  const fs::path log_dir = dir / "logs";
  Fleet fleet({write_deployment(dir, 0).string(), "--log-dir", log_dir.string()}, dir / "out");
  const std::optional<pid_t> leader = fleet.pid_of("leader");
  ASSERT_TRUE(leader.has_value()) << fleet.err();
  wait_until_running(log_dir, fleet);
  ASSERT_EQ(::kill(*leader, SIGKILL), 0);
  ASSERT_TRUE(fleet.process().wait_for_stderr(
      "process died name=leader pid=" + std::to_string(*leader) + " signal=SIGKILL", 20s))
      << fleet.err();
  EXPECT_TRUE(fleet.process().wait_for_stderr("fleet continues running=2", 5s)) << fleet.err();
  // The others are still at work: the follower notices the silent leader (mode to=safe after 10
  // scenario s) and the vessel goes on publishing its state.
  EXPECT_TRUE(wait_for_file_text(log_dir / "follower.log", "to=safe", 30s)) << fleet.err();
  const std::size_t vessel_lines = slurp(log_dir / "vessel.log").size();
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (slurp(log_dir / "vessel.log").size() == vessel_lines &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_GT(slurp(log_dir / "vessel.log").size(), vessel_lines) << "vessel went quiet";
  EXPECT_FALSE(fleet.wait(0ms).has_value()) << "the launcher ended by itself\n" << fleet.err();

  fleet.process().signal(SIGINT);
  const std::optional<int> code = fleet.wait(30s);
  ASSERT_TRUE(code.has_value()) << fleet.err();
  EXPECT_EQ(*code, 3) << fleet.err();
  const std::string err = fleet.err();
  EXPECT_NE(err.find("signal=SIGKILL runtime_s="), std::string::npos);
  EXPECT_TRUE(std::regex_search(err, std::regex("summary name=leader .*result=failed"))) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex("summary name=vessel .*code=0 .*result=stopped")))
      << err;
}

TEST(FleetProcess, StopOnFailureStopsTheFleetAndExitsThree) {
  const fs::path dir = scratch("stop_on_failure");
  const fs::path log_dir = dir / "logs";
  Fleet fleet(
      {write_deployment(dir, 0).string(), "--log-dir", log_dir.string(), "--stop-on-failure"},
      dir / "out");
  const std::optional<pid_t> leader = fleet.pid_of("leader");
  ASSERT_TRUE(leader.has_value()) << fleet.err();
  wait_until_running(log_dir, fleet);
  ASSERT_EQ(::kill(*leader, SIGKILL), 0);
  const std::optional<int> code = fleet.wait(30s);
  ASSERT_TRUE(code.has_value()) << "the fleet did not stop by itself\n" << fleet.err();
  EXPECT_EQ(*code, 3) << fleet.err();
  const std::string err = fleet.err();
  EXPECT_NE(err.find("process died name=leader"), std::string::npos) << err;
  EXPECT_NE(err.find("stopping reason=failure running=2"), std::string::npos) << err;
  for (const std::string name : {"vessel", "follower"}) {
    EXPECT_NE(slurp(log_dir / (name + ".log")).find("stopped reason=signal"), std::string::npos)
        << name;
  }
}

struct BadCase {
  std::string name;
  std::string text;                 // the deployment file
  std::vector<std::string> expect;  // in stderr; "{file}" is the file's path
};

TEST(FleetProcess, BadDeploymentsExitOneNamingFileLineAndField) {
  const std::string profiles = std::string("profiles: \"") + ALONGSIDE_PROFILES_FILE + "\"\n";
  const std::vector<BadCase> cases = {
      {"unknown_field",
       profiles + "domain: 3\nprocess { name: \"leader\" kind: LEADER\n  bogus_field: 1 }\n",
       {"{file}:4: bogus_field: ", "has no field named \"bogus_field\""}},
      {"bad_enum",
       "process {\n  name: \"leader\"\n  kind: CAPTAIN\n}\n",
       {"{file}:3: kind: ", "CAPTAIN"}},
      {"duplicate_name",
       profiles +
           "process { name: \"leader\" kind: LEADER }\nprocess { name: \"leader\" kind: VESSEL }\n",
       {"{file}:3: process[1].name: duplicate process name \"leader\" (first at line 2)"}},
      {"missing_binary",
       profiles +
           "process {\n  name: \"leader\"\n  kind: LEADER\n  binary: \"/nonexistent/bin/x\"\n}\n",
       {"{file}:5: process[0].binary: not found or not executable: /nonexistent/bin/x"}},
      {"bad_values",
       profiles + "domain: 300\ntime_scale: 0\nprocess { name: \"Leader\" kind: LEADER }\n",
       {"{file}:2: domain: 300 is outside 0..232", "{file}:3: time_scale: 0 is outside (0, 1000]",
        "{file}:4: process[0].name: \"Leader\" must match"}},
      {"no_process", profiles, {"at least one process"}},
      {"bad_scenario",
       profiles + "process { name: \"leader\" kind: LEADER config: \"t9.9\" }\n",
       {"{file}:2: process[0].config: neither a builtin scenario"}},
      {"recorder_scenario",
       profiles + "process { name: \"recorder\" kind: RECORDER config: \"t3.3\" }\n",
       {"{file}:2: process[0].config: a record process takes no scenario"}},
      // DDS Security (issue 9): the deployment's security_dir wins over ALONGSIDE_INSECURE=1.
      {"secure_and_insecure",
       profiles + "insecure: true\nsecurity_dir: \"/nonexistent\"\n" +
           "process { name: \"leader\" kind: LEADER }\n",
       {"{file}:2: insecure: insecure and security_dir exclude each other"}},
      {"not_a_pki",
       profiles + "security_dir: \"/nonexistent/pki\"\nprocess { name: \"leader\" kind: LEADER }\n",
       {"{file}:2: security_dir: /nonexistent/pki is not a security directory (no "
        "identity_ca.pem; from deployment)"}},
      {"unknown_identity",
       profiles + "security_dir: \"" + ALONGSIDE_DEV_PKI_DIR + "\"\n" +
           "process {\n  name: \"leader\"\n  kind: LEADER\n  identity: \"captain\"\n}\n",
       {"{file}:6: process[0].identity: no identity \"captain\" in " +
        std::string(ALONGSIDE_DEV_PKI_DIR)}},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path dir = scratch("bad_" + c.name);
    const fs::path file = dir / (c.name + ".pbtxt");
    std::ofstream(file) << c.text;
    Fleet fleet({file.string(), "--log-dir", (dir / "logs").string()}, dir / "out");
    const std::optional<int> code = fleet.wait(30s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 1);
    const std::string err = fleet.err();
    for (std::string want : c.expect) {
      if (const auto at = want.find("{file}"); at != std::string::npos) {
        want.replace(at, 6, file.string());
      }
      EXPECT_NE(err.find(want), std::string::npos) << "want: " << want << "\nin:\n" << err;
    }
    EXPECT_FALSE(fs::exists(dir / "logs")) << "nothing is started for a bad deployment";
  }
}

TEST(FleetProcess, CheckPrintsTheCommandLinesAndStartsNothing) {
  const fs::path dir = scratch("check");
  Fleet fleet({write_deployment(dir, 20).string(), "--check", "--log-dir", (dir / "logs").string()},
              dir / "out");
  const std::optional<int> code = fleet.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << fleet.err();
  const std::string out = fleet.process().stdout_text();
  const std::string common = " --domain " + std::to_string(test_domain()) + " --profiles " +
                             ALONGSIDE_PROFILES_FILE + " --time-scale 10 --duration-s 20";
  for (const auto& name : kShips) {
    EXPECT_NE(out.find("alongside-" + name + " --config t3.3" + common + " --epoch-unix-ns "),
              std::string::npos)
        << name << " missing from\n"
        << out;
    // CTest runs this insecure (ALONGSIDE_INSECURE=1), and says so on every command line.
    EXPECT_NE(out.find("alongside-" + name + " --config t3.3" + common), std::string::npos);
  }
  EXPECT_NE(out.find(" --log-level info --insecure"), std::string::npos) << out;
  EXPECT_EQ(out.find("--security-dir"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "logs"));
}

TEST(FleetProcess, CheckWithASecurityDirGivesEveryProcessItsIdentity) {
  const fs::path dir = scratch("check_secure");
  Fleet fleet({write_deployment(dir, 20).string(), "--check", "--security-dir",
               ALONGSIDE_DEV_PKI_DIR, "--log-dir", (dir / "logs").string()},
              dir / "out");
  const std::optional<int> code = fleet.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << fleet.err();
  const std::string out = fleet.process().stdout_text();
  for (const auto& name : kShips) {
    EXPECT_NE(
        out.find(" --security-dir " + std::string(ALONGSIDE_DEV_PKI_DIR) + " --identity " + name),
        std::string::npos)
        << name << " missing from\n"
        << out;
  }
  EXPECT_EQ(out.find("--insecure"), std::string::npos) << out;
}

TEST(FleetProcess, HelpListsEveryOption) {
  const fs::path dir = scratch("help");
  Fleet fleet({"--help"}, dir / "out");
  const std::optional<int> code = fleet.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  const std::string out = fleet.process().stdout_text();
  for (const char* option : {"deployment", "--check", "--log-dir", "--bin-dir", "--stop-on-failure",
                             "--domain", "--log-level", "--security-dir", "--insecure", "--help"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from\n" << out;
  }
}

}  // namespace
}  // namespace alongside
