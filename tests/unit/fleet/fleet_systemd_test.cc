// Hosts in a deployment and alongside-fleet --emit-systemd (issue 10, docs/hosts.md): the
// checks load_deployment makes on `host` entries and the processes' and servers' `host`, what
// check_hosts_runnable says about a missing namespace, the `ip netns exec` wrapping, and the
// files systemd_files writes per host (every process on its host with the deploy/systemd
// template, the server list and the arguments in its environment file, the Discovery Servers'
// unit, install.sh enabling the servers first). Also: deploy/hosts/alongside_profiles_udp.xml is
// what `deploy/hosts/netns.sh profiles` makes of deploy/qos/alongside_profiles.xml today.
//
// Every process's binary is /bin/true: nothing is started, and no build product is needed.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "services/fleet/deployment.h"

namespace alongside::fleet {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("alongside_fleet_systemd_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A deployment file in a fresh directory: the common fields, then `body`.
fs::path write(const std::string& name, const std::string& body) {
  const fs::path file = scratch(name) / (name + ".pbtxt");
  std::ofstream(file) << "domain: 61\n"
                      << "time_scale: 10\n"
                      << "duration_s: 120\n"
                      << "profiles: \"" << ALONGSIDE_PROFILES_FILE << "\"\n"
                      << "insecure: true\n"
                      << body;
  return file;
}

Plan load(const fs::path& file) { return load_deployment(file, {}, ALONGSIDE_PROFILES_FILE); }

/// The DeploymentError's text of loading `file`, or "" if it loads.
std::string load_error(const fs::path& file) {
  try {
    (void)load(file);
  } catch (const DeploymentError& e) {
    return e.what();
  }
  return {};
}

/// Three hosts: the leader on h1, vessel and follower on h2, monitor and both servers on h3,
/// a recorder on the launching machine.
constexpr const char* kFleet = R"(
host { name: "h1" netns: "alongside-h1" address: "10.77.0.1" }
host { name: "h2" netns: "alongside-h2" address: "10.77.0.2" }
host { name: "h3" netns: "alongside-h3" address: "10.77.0.3" }
discovery_server { name: "ds-primary" id: 0 host: "h3" port: 11811 binary: "/bin/true" }
discovery_server { name: "ds-backup" id: 1 host: "h3" port: 11812 binary: "/bin/true" }
process { name: "leader" kind: LEADER binary: "/bin/true" config: "t3.3" host: "h1"
          args: ["--rate-hz", "20"] }
process { name: "vessel" kind: VESSEL binary: "/bin/true" config: "t3.3" host: "h2" }
process { name: "follower" kind: FOLLOWER binary: "/bin/true" config: "t3.3" host: "h2"
          args: ["--safe-after-s", "3", "--safe-policy", "break_away"] }
process { name: "monitor" kind: MONITOR binary: "/bin/true" config: "t3.3" host: "h3"
          args: ["--steady-from-s", "150"] }
process { name: "recorder" kind: RECORDER binary: "/bin/true" }
)";

std::map<std::string, std::string> by_path(const std::vector<EmittedFile>& files) {
  std::map<std::string, std::string> out;
  for (const EmittedFile& f : files) out[f.path.string()] = f.text;
  return out;
}

const fs::path kTemplates = fs::path(ALONGSIDE_SOURCE_DIR) / "deploy" / "systemd";

TEST(FleetHosts, LoadsHostsAndTakesTheServerAddressFromItsHost) {
  const Plan plan = load(write("hosts", kFleet));
  ASSERT_EQ(plan.hosts.size(), 3U);
  EXPECT_EQ(plan.hosts[2].netns, "alongside-h3");
  ASSERT_EQ(plan.processes.size(), 5U);
  EXPECT_EQ(plan.processes[0].host, "h1");
  EXPECT_EQ(plan.processes[4].host, "");
  ASSERT_EQ(plan.discovery_servers.size(), 2U);
  EXPECT_EQ(plan.discovery_servers[0].address, "10.77.0.3");
  EXPECT_EQ(discovery_server_list(plan), "10.77.0.3:11811;10.77.0.3:11812");
  // Every process (on a host or not) is told of both servers.
  for (const ProcessPlan& p : plan.processes) {
    const std::vector<std::string> env = fleet_environment(plan, p, 0, "/tmp");
    EXPECT_NE(
        std::find(env.begin(), env.end(), "ROS_DISCOVERY_SERVER=10.77.0.3:11811;10.77.0.3:11812"),
        env.end())
        << p.name;
  }
}

TEST(FleetHosts, NetnsHostsRunThroughIpNetnsExec) {
  Plan plan = load(write("wrap", kFleet));
  plan.ip_binary = "/usr/sbin/ip";
  const std::vector<std::string> argv = command_line(plan, plan.processes[0], 42);
  const std::vector<std::string> wrapped = on_host(plan, "h1", argv);
  ASSERT_EQ(wrapped.size(), argv.size() + 4);
  EXPECT_EQ(wrapped[0], "/usr/sbin/ip");
  EXPECT_EQ(wrapped[1], "netns");
  EXPECT_EQ(wrapped[2], "exec");
  EXPECT_EQ(wrapped[3], "alongside-h1");
  EXPECT_EQ(std::vector<std::string>(wrapped.begin() + 4, wrapped.end()), argv);
  // No host, or a host without a namespace: the command line as before.
  EXPECT_EQ(on_host(plan, "", argv), argv);
  plan.hosts[0].netns.clear();
  EXPECT_EQ(on_host(plan, "h1", argv), argv);
}

TEST(FleetHosts, RejectsBadHostsNamingTheField) {
  const std::string unknown =
      load_error(write("unknown",
                       "host { name: \"h1\" }\n"
                       "process { name: \"leader\" kind: LEADER binary: \"/bin/true\" host: "
                       "\"h9\" }\n"));
  EXPECT_NE(unknown.find("process[0].host: unknown host \"h9\" (hosts: h1)"), std::string::npos)
      << unknown;

  const std::string duplicate =
      load_error(write("duplicate",
                       "host { name: \"h1\" address: \"10.77.0.1\" }\n"
                       "host { name: \"h1\" address: \"10.77.0.1\" }\n"
                       "process { name: \"leader\" kind: LEADER binary: \"/bin/true\" }\n"));
  EXPECT_NE(duplicate.find("host[1].name: duplicate host \"h1\" (first at line 6)"),
            std::string::npos)
      << duplicate;
  EXPECT_NE(duplicate.find("host[1].address: 10.77.0.1 is already another host's"),
            std::string::npos)
      << duplicate;

  const std::string server =
      load_error(write("server",
                       "host { name: \"h1\" }\n"
                       "host { name: \"h2\" address: \"10.77.0.2\" }\n"
                       "discovery_server { name: \"a\" id: 0 host: \"h1\" binary: \"/bin/true\" }\n"
                       "discovery_server { name: \"b\" id: 1 host: \"h2\" address: \"10.77.0.9\" "
                       "binary: \"/bin/true\" }\n"
                       "discovery_server { name: \"c\" id: 2 host: \"h7\" binary: \"/bin/true\" }\n"
                       "process { name: \"leader\" kind: LEADER binary: \"/bin/true\" }\n"));
  EXPECT_NE(server.find("discovery_server[0].address: missing: neither the server nor its host "
                        "\"h1\""),
            std::string::npos)
      << server;
  EXPECT_NE(server.find("discovery_server[1].address: 10.77.0.9 is not the address of its host "
                        "\"h2\" (10.77.0.2"),
            std::string::npos)
      << server;
  EXPECT_NE(server.find("discovery_server[2].host: unknown host \"h7\""), std::string::npos)
      << server;

  const std::string reserved =
      load_error(write("reserved",
                       "host { name: \"local\" }\n"
                       "process { name: \"leader\" kind: LEADER binary: \"/bin/true\" }\n"));
  EXPECT_NE(reserved.find("host[0].name: \"local\" is reserved"), std::string::npos) << reserved;
}

TEST(FleetHosts, MissingNamespaceSaysHowToMakeIt) {
  Plan plan = load(write("missing",
                         "host { name: \"h1\" netns: \"alongside-no-such-ns\" }\n"
                         "process { name: \"leader\" kind: LEADER binary: \"/bin/true\" host: "
                         "\"h1\" }\n"));
  try {
    check_hosts_runnable(plan);
    FAIL() << "a missing namespace was accepted";
  } catch (const DeploymentError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(":6: host[0].netns: network namespace \"alongside-no-such-ns\" of host "
                        "\"h1\" (for leader) does not exist on this machine"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("sudo deploy/hosts/netns.sh up 1"), std::string::npos) << what;
    if (::geteuid() != 0) {
      EXPECT_NE(what.find("needs root"), std::string::npos) << what;
    }
  }
  // No netns host used: nothing to check (as before hosts existed).
  Plan plain = load(write("plain",
                          "process { name: \"leader\" kind: LEADER binary: "
                          "\"/bin/true\" }\n"));
  EXPECT_NO_THROW(check_hosts_runnable(plain));
  EXPECT_TRUE(plain.ip_binary.empty());
}

TEST(FleetSystemd, EveryProcessOnItsHostWithTheServersAndItsArgs) {
  const Plan plan = load(write("emit", kFleet));
  const std::map<std::string, std::string> files = by_path(systemd_files(plan, kTemplates));
  std::string listing;
  for (const auto& [path, text] : files) listing += path + "\n";

  // h1: the leader only, with the repository's template as it is.
  ASSERT_EQ(files.count("h1/alongside-leader@.service"), 1U) << listing;
  EXPECT_EQ(files.at("h1/alongside-leader@.service"),
            slurp(kTemplates / "alongside-leader@.service"));
  const std::string leader = files.at("h1/env/emit-leader.env");
  for (const char* line :
       {"ALONGSIDE_DOMAIN=61\n", "ALONGSIDE_TIME_SCALE=10\n", "ALONGSIDE_DURATION_S=120\n",
        "ALONGSIDE_CONFIG=t3.3\n", "ALONGSIDE_INSECURE=1\n", "ALONGSIDE_LEADER_ARGS=--rate-hz 20\n",
        "ROS_DISCOVERY_SERVER=10.77.0.3:11811;10.77.0.3:11812\n"}) {
    EXPECT_NE(leader.find(line), std::string::npos) << line << "\n" << leader;
  }
  EXPECT_NE(leader.find(std::string("ALONGSIDE_PROFILES=") + ALONGSIDE_PROFILES_FILE + "\n"),
            std::string::npos)
      << leader;
  EXPECT_EQ(files.count("h1/alongside-vessel@.service"), 0U) << listing;
  EXPECT_EQ(files.count("h1/alongside-discovery-server@.service"), 0U) << listing;
  EXPECT_EQ(files.at("h1/install.sh")
                .find("systemctl enable --now alongside-leader@emit-leader"
                      ".service\n"),
            files.at("h1/install.sh").rfind("systemctl enable"))
      << files.at("h1/install.sh");

  // h2: vessel and follower, the follower's own arguments in its kind's variable.
  for (const char* path : {"h2/alongside-vessel@.service", "h2/alongside-follower@.service",
                           "h2/env/emit-vessel.env", "h2/env/emit-follower.env", "h2/install.sh"}) {
    EXPECT_EQ(files.count(path), 1U) << path << "\n" << listing;
  }
  EXPECT_EQ(files.count("h2/alongside-leader@.service"), 0U) << listing;
  const std::string follower = files.at("h2/env/emit-follower.env");
  EXPECT_NE(follower.find("ALONGSIDE_FOLLOWER_ARGS=--safe-after-s 3 --safe-policy break_away\n"),
            std::string::npos)
      << follower;
  EXPECT_NE(follower.find("ROS_DISCOVERY_SERVER=10.77.0.3:11811;10.77.0.3:11812\n"),
            std::string::npos)
      << follower;

  // h3: the monitor (its template has no --config: the scenario goes with its arguments) and
  // both servers, started first.
  const std::string monitor = files.at("h3/env/emit-monitor.env");
  EXPECT_NE(monitor.find("ALONGSIDE_MONITOR_ARGS=--config t3.3 --steady-from-s 150\n"),
            std::string::npos)
      << monitor;
  const std::string server_unit = files.at("h3/alongside-discovery-server@.service");
  EXPECT_NE(server_unit.find("ExecStart=/bin/true -i ${ALONGSIDE_DS_ID} -l ${ALONGSIDE_DS_ADDRESS} "
                             "-p ${ALONGSIDE_DS_PORT}\n"),
            std::string::npos)
      << server_unit;
  EXPECT_NE(server_unit.find("EnvironmentFile=/etc/alongside/%i.env"), std::string::npos);
  const std::string backup = files.at("h3/env/emit-ds-backup.env");
  EXPECT_NE(
      backup.find("ALONGSIDE_DS_ID=1\nALONGSIDE_DS_ADDRESS=10.77.0.3\nALONGSIDE_DS_PORT=11812\n"),
      std::string::npos)
      << backup;
  const std::string install = files.at("h3/install.sh");
  const std::size_t primary_at =
      install.find("systemctl enable --now alongside-discovery-server@emit-ds-primary.service");
  const std::size_t backup_at =
      install.find("systemctl enable --now alongside-discovery-server@emit-ds-backup.service");
  const std::size_t monitor_at =
      install.find("systemctl enable --now alongside-monitor@emit-monitor.service");
  ASSERT_NE(primary_at, std::string::npos) << install;
  ASSERT_NE(backup_at, std::string::npos) << install;
  ASSERT_NE(monitor_at, std::string::npos) << install;
  EXPECT_LT(primary_at, monitor_at);
  EXPECT_LT(backup_at, monitor_at);

  // The recorder names no host and has no template: a unit of its own on "local", with the
  // launcher's command line but no shared epoch.
  const std::string recorder = files.at("local/alongside-emit-recorder.service");
  EXPECT_NE(recorder.find("ExecStart=/bin/true --domain 61 "), std::string::npos) << recorder;
  EXPECT_EQ(recorder.find("--epoch-unix-ns"), std::string::npos) << recorder;
  EXPECT_NE(recorder.find("Environment=\"ROS_DISCOVERY_SERVER=10.77.0.3:11811;10.77.0.3:11812\""),
            std::string::npos)
      << recorder;

  // Nothing else: four directories.
  for (const auto& [path, text] : files) {
    const std::string dir = fs::path(path).begin()->string();
    EXPECT_TRUE(dir == "h1" || dir == "h2" || dir == "h3" || dir == "local") << path;
  }
}

TEST(FleetSystemd, OneHostOnlyAndWhatCannotBeWritten) {
  const Plan plan = load(write("one", kFleet));
  const std::vector<EmittedFile> h2 = systemd_files(plan, kTemplates, "h2");
  ASSERT_FALSE(h2.empty());
  for (const EmittedFile& f : h2) EXPECT_EQ(f.path.begin()->string(), "h2") << f.path;

  try {
    (void)systemd_files(plan, kTemplates, "h9");
    FAIL() << "an unknown --host was accepted";
  } catch (const DeploymentError& e) {
    EXPECT_NE(std::string(e.what()).find("--host: unknown host \"h9\" (hosts: h1, h2, h3, local)"),
              std::string::npos)
        << e.what();
  }
  try {
    (void)systemd_files(plan, "/nonexistent/templates");
    FAIL() << "missing templates were accepted";
  } catch (const DeploymentError& e) {
    EXPECT_NE(std::string(e.what()).find("no systemd template /nonexistent/templates/"
                                         "alongside-leader@.service"),
              std::string::npos)
        << e.what();
  }
  const Plan spaced = load(write("spaced",
                                 "process { name: \"leader\" kind: LEADER binary: "
                                 "\"/bin/true\" args: [\"--name\", \"two words\"] }\n"));
  try {
    (void)systemd_files(spaced, kTemplates);
    FAIL() << "an argument with a space was accepted";
  } catch (const DeploymentError& e) {
    EXPECT_NE(std::string(e.what()).find("process[0].args: --name 'two words': an argument with "
                                         "white space"),
              std::string::npos)
        << e.what();
  }
}

TEST(FleetHosts, UdpProfilesAreUpToDate) {
  const fs::path script = fs::path(ALONGSIDE_SOURCE_DIR) / "deploy" / "hosts" / "netns.sh";
  const std::string command = "bash '" + script.string() + "' profiles";
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string made;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) made.append(buf, n);
  ASSERT_EQ(::pclose(pipe), 0) << command;
  const std::string kept =
      slurp(fs::path(ALONGSIDE_SOURCE_DIR) / "deploy" / "hosts" / "alongside_profiles_udp.xml");
  EXPECT_EQ(made, kept)
      << "deploy/hosts/alongside_profiles_udp.xml is stale: run "
         "deploy/hosts/netns.sh profiles > deploy/hosts/alongside_profiles_udp.xml";
  EXPECT_NE(kept.find("<useBuiltinTransports>false</useBuiltinTransports>"), std::string::npos);
  const std::size_t def = kept.find(
      "<participant profile_name=\"alongside_participant\" "
      "is_default_profile=\"true\">");
  ASSERT_NE(def, std::string::npos);
  const std::string block = kept.substr(def, kept.find("</participant>", def) - def);
  EXPECT_NE(block.find("<transport_id>alongside_udpv4</transport_id>"), std::string::npos) << block;
  EXPECT_NE(block.find("<useBuiltinTransports>false</useBuiltinTransports>"), std::string::npos)
      << block;
}

}  // namespace
}  // namespace alongside::fleet
