// alongside-monitor's console server (docs/console.md) as the fleet runs it: the real process on
// a test-unique DDS domain with --http-port 0 (the port read from --http-url-file), driven by
// cpp-httplib clients, raw sockets and the test's own DDS endpoints. Every wait has a deadline
// and waits for a condition (an event, a log line, a sample); nothing sleeps and hopes.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

// clang-format off
// Last: httplib.h includes <resolv.h>, whose _res macro breaks Eigen headers included after it.
#include <httplib.h>
// clang-format on

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using SetpointReader = dds::Reader<dds::StationSetpoint, dds::StationSetpointPubSubType>;

constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::uint32_t kVesselMmsi = 257'000'002;
constexpr const char* kToken = "console-test-token-0123456789";
constexpr const char* kJson = "application/json";
constexpr double kPi = std::numbers::pi;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "monitor_web_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// One alongside-monitor with its console on an ephemeral port of 127.0.0.1.
class Monitor {
 public:
  struct Options {
    bool token = true;  ///< --operator-token-file with kToken
    std::vector<std::string> extra;
  };

  Monitor(const std::string& name, const Options& o) : dir_(scratch(name)) {
    status_path_ = dir_ / "status.jsonl";
    const fs::path url_file = dir_ / "url.txt";
    std::vector<std::string> args = {ALONGSIDE_MONITOR_BIN,
                                     "--config",
                                     "t5.1",
                                     "--time-scale",
                                     "10",
                                     "--domain",
                                     std::to_string(testing::test_domain()),
                                     "--profiles",
                                     ALONGSIDE_PROFILES_FILE,
                                     "--display",
                                     "off",
                                     "--status-out",
                                     status_path_.string(),
                                     "--http-port",
                                     "0",
                                     "--http-url-file",
                                     url_file.string()};
    if (o.token) {
      const fs::path token_file = dir_ / "token";
      std::ofstream(token_file) << kToken << "\n";
      args.insert(args.end(), {"--operator-token-file", token_file.string()});
    }
    args.insert(args.end(), o.extra.begin(), o.extra.end());
    process_ = std::make_unique<testing::Process>(args, dir_ / "out");
    // The URL file appears once the server is listening (written whole, then renamed).
    const auto until = Clock::now() + 30s;
    while (Clock::now() < until) {
      std::ifstream in(url_file);
      std::string url;
      if (in && std::getline(in, url) && !url.empty()) {
        const std::string prefix = "http://127.0.0.1:";
        if (url.rfind(prefix, 0) != 0) throw std::runtime_error("unexpected URL " + url);
        port_ = std::stoi(url.substr(prefix.size()));
        url_ = url;
        return;
      }
      if (process_->wait(0ms)) break;  // exited early
      std::this_thread::sleep_for(10ms);
    }
    throw std::runtime_error("no --http-url-file within 30 s\n" + process_->stderr_text());
  }

  int port() const { return port_; }
  const std::string& url() const { return url_; }
  testing::Process& process() { return *process_; }
  const fs::path& status_path() const { return status_path_; }
  std::string err() const { return process_->stderr_text(); }

  std::unique_ptr<httplib::Client> client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
    c->set_read_timeout(10, 0);
    c->set_connection_timeout(5, 0);
    return c;
  }

  httplib::Result post(const std::string& path, const std::string& body,
                       std::optional<std::string> token = kToken,
                       const std::string& content_type = kJson) const {
    httplib::Headers h;
    if (token) h.emplace("Authorization", "Bearer " + *token);
    return client()->Post(path, h, body, content_type);
  }

 private:
  fs::path dir_, status_path_;
  std::unique_ptr<testing::Process> process_;
  int port_ = 0;
  std::string url_;
};

/// One event of an SSE stream, with its arrival time.
struct SseEvent {
  std::string name;
  json data;
  Clock::time_point at;
};

/// An EventSource-like reader of /api/events on a thread of its own.
class SseClient {
 public:
  explicit SseClient(int port) {
    thread_ = std::thread([this, port] {
      httplib::Client c("127.0.0.1", port);
      c.set_read_timeout(10, 0);
      auto r = c.Get(
          "/api/events",
          [this](const httplib::Response& res) {
            std::lock_guard<std::mutex> lock(mutex_);
            status_ = res.status;
            content_type_ = res.get_header_value("Content-Type");
            return true;
          },
          [this](const char* data, std::size_t n) {
            feed(std::string(data, n));
            return !stop_.load();
          });
      std::lock_guard<std::mutex> lock(mutex_);
      ended_ = true;
      if (r && status_ == 0) status_ = r->status;
      changed_.notify_all();
    });
  }
  ~SseClient() {
    stop_ = true;
    thread_.join();
  }

  /// The first event from index `from` on (updated past it) that satisfies pred.
  std::optional<SseEvent> wait_for(const std::function<bool(const SseEvent&)>& pred,
                                   std::chrono::milliseconds deadline, std::size_t& from) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto until = Clock::now() + deadline;
    for (;;) {
      for (; from < events_.size(); ++from) {
        if (pred(events_[from])) return events_[from++];
      }
      if (ended_ || changed_.wait_until(lock, until) == std::cv_status::timeout) {
        for (; from < events_.size(); ++from) {
          if (pred(events_[from])) return events_[from++];
        }
        return std::nullopt;
      }
    }
  }
  std::optional<SseEvent> wait_for(const std::function<bool(const SseEvent&)>& pred,
                                   std::chrono::milliseconds deadline) {
    std::size_t from = 0;
    return wait_for(pred, deadline, from);
  }
  /// Waits until the stream has ended (or the deadline passes); the HTTP status.
  std::optional<int> wait_ended(std::chrono::milliseconds deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!changed_.wait_for(lock, deadline, [this] { return ended_; })) return std::nullopt;
    return status_;
  }
  std::vector<SseEvent> events() {
    std::lock_guard<std::mutex> lock(mutex_);
    return events_;
  }
  std::string head() {
    std::lock_guard<std::mutex> lock(mutex_);
    return head_;
  }
  std::string content_type() {
    std::lock_guard<std::mutex> lock(mutex_);
    return content_type_;
  }

 private:
  void feed(const std::string& chunk) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (head_.size() < 256) head_ += chunk.substr(0, 256 - head_.size());
    buffer_ += chunk;
    for (std::size_t end; (end = buffer_.find("\n\n")) != std::string::npos;) {
      const std::string block = buffer_.substr(0, end);
      buffer_.erase(0, end + 2);
      SseEvent e;
      e.at = Clock::now();
      std::string data;
      std::istringstream lines(block);
      for (std::string line; std::getline(lines, line);) {
        if (line.rfind("event: ", 0) == 0) e.name = line.substr(7);
        if (line.rfind("data: ", 0) == 0) data += (data.empty() ? "" : "\n") + line.substr(6);
      }
      if (e.name.empty()) continue;  // retry: line, heartbeat comments
      e.data = json::parse(data, nullptr, false);
      events_.push_back(std::move(e));
    }
    changed_.notify_all();
  }

  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<SseEvent> events_;
  std::string buffer_, head_, content_type_;
  int status_ = 0;
  bool ended_ = false;
};

bool is_state(const SseEvent& e) { return e.name == "state" && e.data.is_object(); }
bool is_alarms(const SseEvent& e) { return e.name == "alarms" && e.data.is_object(); }

/// The alarm `id` listed in an alarms event (or GET /api/state), if any.
std::optional<json> alarm_in(const json& event, const std::string& id) {
  if (!event.contains("alarms")) return std::nullopt;
  for (const json& a : event["alarms"]) {
    if (a.value("id", "") == id) return a;
  }
  return std::nullopt;
}

/// A raw TCP connection that asks for /api/events and then never reads (a tiny receive buffer,
/// so the server's side fills quickly). Closed on destruction.
class StalledConsole {
 public:
  explicit StalledConsole(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd_ < 0) throw std::runtime_error("socket");
    const int rcvbuf = 1024;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
      throw std::runtime_error("connect");
    }
    sockaddr_in local{};
    socklen_t len = sizeof(local);
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &len);
    local_port_ = ntohs(local.sin_port);
    const std::string req = "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    if (::send(fd_, req.data(), req.size(), 0) != static_cast<ssize_t>(req.size())) {
      throw std::runtime_error("send");
    }
  }
  ~StalledConsole() { ::close(fd_); }
  /// "127.0.0.1:PORT" as the server logs it.
  std::string client() const { return "127.0.0.1:" + std::to_string(local_port_); }

 private:
  int fd_ = -1;
  int local_port_ = 0;
};

/// Reads the JSON Lines status stream written so far.
std::vector<json> status_lines(const fs::path& path) {
  std::vector<json> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    const json j = json::parse(line, nullptr, false);
    if (!j.is_discarded()) out.push_back(j);
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// ---- tests
// ---------------------------------------------------------------------------------------

TEST(MonitorWeb, ServesThePageHelloStateAndFleet) {
  Monitor m("serve", {});
  auto c = m.client();
  const auto page = c->Get("/");
  ASSERT_TRUE(page) << m.err();
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(page->body.find("<html"), std::string::npos);
  const auto js = c->Get("/vendor/uPlot.iife.min.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_EQ(js->get_header_value("Content-Type"), "text/javascript; charset=utf-8");

  const auto hello = c->Get("/api/hello");
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->status, 200);
  EXPECT_EQ(hello->get_header_value("Content-Type"), kJson);
  const json h = json::parse(hello->body);
  EXPECT_EQ(h["type"], "hello");
  EXPECT_EQ(h["read_only"], false);
  EXPECT_EQ(h["leader_mmsi"], kLeaderMmsi);
  EXPECT_EQ(h["vessel_mmsi"], kVesselMmsi);
  EXPECT_EQ(h["scenario"], "t5.1");
  EXPECT_EQ(h["time_scale"], 10.0);
  // The scenario's hulls (model::VesselParameters) and the vessel's thrust limits.
  EXPECT_GT(h["hulls"][std::to_string(kLeaderMmsi)]["length_m"].get<double>(), 0.0);
  EXPECT_GT(h["hulls"][std::to_string(kVesselMmsi)]["beam_m"].get<double>(), 0.0);
  EXPECT_GT(h["thrust_limits"]["surge_n"].get<double>(), 0.0);

  const auto state = c->Get("/api/state");
  ASSERT_TRUE(state);
  EXPECT_EQ(state->status, 200);
  const json s = json::parse(state->body);
  EXPECT_EQ(s["type"], "state");
  EXPECT_TRUE(s["leader"].is_null());  // nobody publishes in this test
  EXPECT_TRUE(s["links"].is_array());
  const auto fleet = c->Get("/api/fleet");
  ASSERT_TRUE(fleet);
  EXPECT_EQ(fleet->status, 200);
  const json f = json::parse(fleet->body);
  EXPECT_EQ(f["type"], "fleet");
  EXPECT_EQ(f["columns"][0], "mmsi");
  EXPECT_NE(m.err().find("console listening url=" + m.url()), std::string::npos) << m.err();
  // Issue 9: the tests run insecure (ALONGSIDE_INSECURE=1): hello says so, for the red banner.
  EXPECT_EQ(h["security"]["mode"], "insecure");
  EXPECT_NE(h["security"]["warning"].get<std::string>().find("DDS Security is off"),
            std::string::npos);
  EXPECT_TRUE(h["read_only_reason"].is_null());
}

/// The audit log's lines (JSON objects).
std::vector<json> audit_lines(const fs::path& path) {
  std::vector<json> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(json::parse(line));
  }
  return out;
}

// Issue 9: every operator login, command and acknowledgement, accepted or refused, is in the
// audit log with its origin (client address and login id) and the setpoint's values.
TEST(MonitorWeb, AuditLogHoldsEveryLoginCommandAndRefusal) {
  const fs::path audit = scratch("audit_file") / "monitor.audit.jsonl";
  Monitor m("audit", {.token = true, .extra = {"--audit-log", audit.string()}});
  auto c = m.client();
  const httplib::Headers good = {{"Authorization", std::string("Bearer ") + kToken}};
  const auto login = c->Post("/api/login", good, "{}", kJson);
  ASSERT_TRUE(login) << m.err();
  ASSERT_EQ(login->status, 200) << login->body;
  const std::string login_id = json::parse(login->body)["login_id"].get<std::string>();
  EXPECT_EQ(login_id, "1");
  const auto bad_login =
      c->Post("/api/login", {{"Authorization", "Bearer not-the-token-0000000"}}, "{}", kJson);
  ASSERT_TRUE(bad_login);
  EXPECT_EQ(bad_login->status, 403);
  EXPECT_EQ(c->Post("/api/login", "{}", kJson)->status, 401);
  EXPECT_EQ(c->Get("/api/login")->status, 405);

  httplib::Headers with_login = good;
  with_login.emplace("X-Alongside-Login", login_id);
  const auto cmd = c->Post("/api/command", with_login,
                           R"({"command": "set_station", "distance_m": 3.0, "bearing_rad": 1.5,
                               "heading_offset_rad": 0.25, "confirm": true})",
                           kJson);
  ASSERT_TRUE(cmd);
  ASSERT_EQ(cmd->status, 202) << cmd->body;
  EXPECT_EQ(c->Post("/api/command", with_login, R"({"command": "approach"})", kJson)->status, 400);
  EXPECT_EQ(
      m.post("/api/command", R"({"command": "approach", "confirm": true})", std::nullopt)->status,
      401);
  EXPECT_EQ(m.post("/api/command", R"({"command": "approach", "confirm": true})",
                   "wrong-token-wrong-token")
                ->status,
            403);
  EXPECT_EQ(c->Post("/api/alarms/ack", with_login, R"({"id": "nothing"})", kJson)->status, 404);

  const std::vector<json> lines = audit_lines(audit);
  ASSERT_EQ(lines.size(), 8U) << m.err();
  const auto event = [&](std::size_t i) { return lines[i]["event"].get<std::string>(); };
  EXPECT_EQ(event(0), "operator_login");
  EXPECT_EQ(event(1), "operator_login_refused");
  EXPECT_EQ(lines[1]["reason"], "wrong_token");
  EXPECT_EQ(event(2), "operator_login_refused");
  EXPECT_EQ(lines[2]["reason"], "no_token");
  EXPECT_EQ(event(3), "operator_command");
  EXPECT_EQ(event(4), "operator_command_refused");
  EXPECT_EQ(lines[4]["reason"], "bad_request");
  EXPECT_EQ(event(5), "operator_command_refused");
  EXPECT_EQ(lines[5]["reason"], "no_token");
  EXPECT_EQ(event(6), "operator_command_refused");
  EXPECT_EQ(lines[6]["reason"], "wrong_token");
  EXPECT_EQ(event(7), "operator_ack_refused");
  for (const json& l : lines) {
    EXPECT_EQ(l["process"], "monitor") << l;
    EXPECT_FALSE(l.contains("identity")) << l;  // insecure: no authenticated identity
    EXPECT_EQ(l["origin"].get<std::string>().rfind("console client=127.0.0.1:", 0), 0U) << l;
    EXPECT_GT(l["time_unix_ns"].get<std::int64_t>(), 0) << l;
  }
  EXPECT_NE(lines[0]["origin"].get<std::string>().find(" login=1"), std::string::npos);
  const json& accepted = lines[3];
  EXPECT_NE(accepted["origin"].get<std::string>().find(" login=1"), std::string::npos) << accepted;
  EXPECT_EQ(accepted["topic"], "alongside/station_setpoint");
  EXPECT_EQ(accepted["mmsi"], kVesselMmsi);
  EXPECT_EQ(accepted["sequence_number"], 1);
  EXPECT_GT(accepted["source_time_ns"].get<std::int64_t>(), 0);
  const std::string detail = accepted["detail"].get<std::string>();
  for (const char* part : {"command=set_station", "action=ACTION_SET_STATION", "distance_m=3",
                           "bearing_rad=1.5", "heading_offset_rad=0.25", "leader_mmsi=257000001"}) {
    EXPECT_NE(detail.find(part), std::string::npos) << part << " in " << detail;
  }
  EXPECT_NE(lines[5]["origin"].get<std::string>().find(" login=none"), std::string::npos);
  EXPECT_EQ(lines[5]["mmsi"], kVesselMmsi);
  EXPECT_NE(m.err().find("audit_log=" + audit.string()), std::string::npos) << m.err();
}

TEST(MonitorWeb, EventStreamSendsHelloThenStateAtThePeriodAndFleetEverySecond) {
  Monitor m("events", {});
  SseClient sse(m.port());
  std::size_t at = 0;
  const auto first = sse.wait_for([](const SseEvent&) { return true; }, 10s, at);
  ASSERT_TRUE(first) << m.err();
  EXPECT_EQ(first->name, "hello");
  EXPECT_EQ(first->data["type"], "hello");
  EXPECT_EQ(sse.content_type(), "text/event-stream");
  EXPECT_EQ(sse.head().rfind("retry: ", 0), 0U) << sse.head();

  // 40 state events after the first one: about 4 wall seconds at --web-period-s 0.1.
  const auto t0 = Clock::now();
  std::vector<SseEvent> states;
  while (states.size() < 41) {
    const auto e = sse.wait_for(is_state, 5s, at);
    ASSERT_TRUE(e) << "state events stopped after " << states.size() << "\n" << m.err();
    states.push_back(*e);
  }
  std::vector<double> wall, scenario;
  for (std::size_t i = 2; i < states.size(); ++i) {  // the first two may be queued together
    wall.push_back(std::chrono::duration<double>(states[i].at - states[i - 1].at).count());
    scenario.push_back(states[i].data["t_s"].get<double>() -
                       states[i - 1].data["t_s"].get<double>());
    EXPECT_GT(scenario.back(), 0.0) << "t_s goes forward";
  }
  EXPECT_NEAR(median(wall), 0.1, 0.04) << "wall period";
  EXPECT_NEAR(median(scenario), 1.0, 0.4) << "scenario period at time scale 10";
  EXPECT_LT(*std::max_element(wall.begin(), wall.end()), 1.5);
  int fleets = 0;
  for (const SseEvent& e : sse.events()) {
    if (e.name == "fleet" && e.at >= t0) {
      ++fleets;
      EXPECT_EQ(e.data["type"], "fleet");
    }
  }
  const double span_s = std::chrono::duration<double>(states.back().at - t0).count();
  EXPECT_GE(fleets, static_cast<int>(span_s) - 1) << "a fleet event every wall second";
  EXPECT_LE(fleets, static_cast<int>(span_s) + 2);
}

TEST(MonitorWeb, RefusalsGetTheirStatusAndAreLogged) {
  Monitor m("refusals", {.token = true, .extra = {"--min-separation-m", "0.5"}});
  const std::string approach = R"({"command": "approach", "confirm": true})";
  struct Case {
    std::string what;
    httplib::Result result;
    int status;
    std::string in_error;
  };
  std::vector<Case> cases;
  cases.push_back({"no token", m.post("/api/command", approach, std::nullopt), 401, "token"});
  cases.push_back({"wrong token", m.post("/api/command", approach, "not-the-token-at-all"), 403,
                   "wrong operator token"});
  cases.push_back({"oversized body",
                   m.post("/api/command", R"({"command": "approach", "confirm": true, "pad": ")" +
                                              std::string(5000, 'x') + "\"}"),
                   413, "4096"});
  cases.push_back(
      {"malformed JSON", m.post("/api/command", "{\"command\": "), 400, "malformed JSON"});
  cases.push_back({"unknown command",
                   m.post("/api/command", R"({"command": "self_destruct", "confirm": true})"), 400,
                   "field command"});
  cases.push_back(
      {"no confirmation", m.post("/api/command", R"({"command": "approach"})"), 400, "confirm"});
  cases.push_back({"station inside the minimum separation",
                   m.post("/api/command",
                          R"({"command": "set_station", "distance_m": 0.3, "bearing_rad": 0,
                              "heading_offset_rad": 0, "confirm": true})"),
                   400, "distance_m"});
  cases.push_back({"not JSON", m.post("/api/command", approach, kToken, "text/plain"), 415,
                   "application/json"});
  cases.push_back({"unknown alarm", m.post("/api/alarms/ack", R"({"id": "no_such_alarm"})"), 404,
                   "no_such_alarm"});
  auto c = m.client();
  cases.push_back({"unknown path", c->Get("/api/nothing"), 404, "no such path"});
  cases.push_back({"unknown file", c->Get("/nothing.html"), 404, "no such path"});
  cases.push_back({"outside the root", c->Get("/../../etc/passwd"), 404, "no such path"});
  cases.push_back({"GET of a POST path", c->Get("/api/command"), 405, "POST"});
  cases.push_back({"POST of a GET path", c->Post("/api/state", "{}", kJson), 405, "GET"});
  cases.push_back({"DELETE of a file", c->Delete("/index.html"), 405, "GET"});
  for (const Case& x : cases) {
    SCOPED_TRACE(x.what);
    ASSERT_TRUE(x.result) << httplib::to_string(x.result.error());
    EXPECT_EQ(x.result->status, x.status) << x.result->body;
    EXPECT_EQ(x.result->get_header_value("Content-Type"), kJson);
    const json body = json::parse(x.result->body, nullptr, false);
    ASSERT_TRUE(body.is_object()) << x.result->body;
    EXPECT_NE(body.value("error", "").find(x.in_error), std::string::npos) << x.result->body;
  }
  // A chunked body is cut at 4 KiB too (httplib bounds only a Content-Length): 413, and the
  // connection ends after the response (the rest of the body is not read as a request).
  {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(m.port()));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    std::string req = std::string("POST /api/command HTTP/1.1\r\nHost: 127.0.0.1\r\n") +
                      "Authorization: Bearer " + kToken +
                      "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
    for (int i = 0; i < 4; ++i) req += "800\r\n" + std::string(0x800, ' ') + "\r\n";
    req += "0\r\n\r\n";
    ASSERT_EQ(::send(fd, req.data(), req.size(), MSG_NOSIGNAL), static_cast<ssize_t>(req.size()));
    const timeval tv{10, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    std::string got;
    char buf[4096];
    ssize_t n = 0;
    while ((n = ::recv(fd, buf, sizeof(buf), 0)) > 0) got.append(buf, n);
    ::close(fd);
    EXPECT_EQ(n, 0) << "the connection did not end after the 413 (recv timed out)";
    EXPECT_EQ(got.rfind("HTTP/1.1 413", 0), 0U) << got;
    EXPECT_NE(got.find("larger than 4096 bytes"), std::string::npos) << got;
  }
  const std::string unknown = cases[4].result->body;
  EXPECT_EQ(json::parse(unknown)["field"], "command") << unknown;
  // Each refusal: one warn line with the client address, method, path and status.
  ASSERT_TRUE(m.process().wait_for_stderr("status=405", 10s)) << m.err();
  const std::string err = m.err();
  for (const char* s : {"status=401", "status=403", "status=413", "status=400", "status=415",
                        "status=404", "path=\"/api/nothing\"", "method=DELETE"}) {
    EXPECT_NE(err.find(s), std::string::npos) << s << "\n" << err;
  }
  EXPECT_NE(err.find("http refused client=127.0.0.1:"), std::string::npos) << err;
  EXPECT_EQ(err.find("operator command client="), std::string::npos) << "nothing was accepted";
  // The server still answers after all that.
  const auto hello = m.client()->Get("/api/hello");
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->status, 200);
}

TEST(MonitorWeb, ReadOnlyWithoutATokenAndTokenFromTheEnvironment) {
  ::unsetenv("ALONGSIDE_OPERATOR_TOKEN");
  {
    Monitor m("read_only", {.token = false, .extra = {}});
    const json hello = json::parse(m.client()->Get("/api/hello")->body);
    EXPECT_EQ(hello["read_only"], true);
    const auto cmd = m.post("/api/command", R"({"command": "approach", "confirm": true})");
    ASSERT_TRUE(cmd);
    EXPECT_EQ(cmd->status, 403);
    EXPECT_NE(cmd->body.find("read-only"), std::string::npos) << cmd->body;
    const auto ack = m.post("/api/alarms/ack", R"({"id": "report_gap"})");
    ASSERT_TRUE(ack);
    EXPECT_EQ(ack->status, 403);
    EXPECT_NE(m.err().find("operator_token=none (read-only)"), std::string::npos) << m.err();
  }
  ::setenv("ALONGSIDE_OPERATOR_TOKEN", "  environment-token-0123456789\n", 1);
  Monitor m("env_token", {.token = false, .extra = {}});
  ::unsetenv("ALONGSIDE_OPERATOR_TOKEN");
  EXPECT_EQ(json::parse(m.client()->Get("/api/hello")->body)["read_only"], false);
  const auto ok = m.post("/api/command", R"({"command": "approach", "confirm": true})",
                         "environment-token-0123456789");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 202) << ok->body;
  EXPECT_NE(m.err().find("operator_token=environment ALONGSIDE_OPERATOR_TOKEN"), std::string::npos)
      << m.err();
}

TEST(MonitorWeb, AcceptedCommandsArePublishedAsStationSetpoints) {
  dds::ParticipantOptions po;
  po.domain_id = testing::test_domain();
  po.profiles_file = ALONGSIDE_PROFILES_FILE;
  po.insecure = true;  // the monitor runs insecure too (ALONGSIDE_INSECURE=1)
  dds::Participant participant(po);
  SetpointReader setpoints(participant, "alongside/station_setpoint", "station_setpoint_reader");
  Monitor m("commands", {});
  ASSERT_TRUE(setpoints.wait_for_match(20s)) << "the monitor's StationSetpoint writer\n" << m.err();
  const auto take = [&]() -> std::optional<ais::StationSetpoint> {
    const auto got = setpoints.take(10s);
    if (!got) return std::nullopt;
    return dds::to_plain(*got);
  };
  const std::int64_t before_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count();

  const auto r = m.post("/api/command",
                        R"({"command": "set_station", "distance_m": 3.0, "bearing_rad": 1.5708,
                            "heading_offset_rad": -0.1, "confirm": true})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  const json reply = json::parse(r->body);
  EXPECT_EQ(reply["accepted"], true);
  EXPECT_EQ(reply["sequence_number"], 1);
  const std::optional<ais::StationSetpoint> set = take();
  ASSERT_TRUE(set) << m.err();
  EXPECT_EQ(set->action, ais::StationAction::kSetStation);
  EXPECT_EQ(set->vessel_mmsi, kVesselMmsi);
  EXPECT_EQ(set->leader_mmsi, kLeaderMmsi);
  EXPECT_EQ(set->sequence_number, 1U);
  EXPECT_EQ(set->distance_m, 3.0);
  EXPECT_EQ(set->bearing_rad, 1.5708);
  EXPECT_EQ(set->heading_offset_rad, -0.1);
  EXPECT_EQ(set->scheme, ais::Scheme::kUnspecified);
  // The scenario clock's time: the epoch is the monitor's start (now), at time scale 10, so
  // the source time is at or after the wall clock.
  EXPECT_GE(set->source_time_ns, before_ns - 1'000'000'000);

  const auto sw = m.post("/api/command",
                         R"({"command": "switch_scheme", "scheme": "virtual_vehicle",
                             "confirm": true})");
  ASSERT_TRUE(sw);
  ASSERT_EQ(sw->status, 202) << sw->body;
  const auto scheme = take();
  ASSERT_TRUE(scheme);
  EXPECT_EQ(scheme->action, ais::StationAction::kSwitchScheme);
  EXPECT_EQ(scheme->scheme, ais::Scheme::kVirtualVehicle);
  EXPECT_EQ(scheme->sequence_number, 2U);
  // Without a CoordinationStatus the station in force is the scenario's (t5.1: 1 m to port).
  EXPECT_EQ(scheme->distance_m, 1.0);
  EXPECT_NEAR(scheme->bearing_rad, -kPi / 2, 1e-12);

  ASSERT_EQ(m.post("/api/command", R"({"command": "break_away", "confirm": true})")->status, 202);
  const auto away = take();
  ASSERT_TRUE(away);
  EXPECT_EQ(away->action, ais::StationAction::kBreakAway);
  EXPECT_EQ(away->sequence_number, 3U);
  ASSERT_EQ(m.post("/api/command", R"({"command": "approach", "confirm": true})")->status, 202);
  const auto in = take();
  ASSERT_TRUE(in);
  EXPECT_EQ(in->action, ais::StationAction::kApproach);
  EXPECT_EQ(in->sequence_number, 4U);
  EXPECT_GT(in->source_time_ns, set->source_time_ns);

  // A refused command writes nothing.
  ASSERT_EQ(m.post("/api/command", R"({"command": "approach"})")->status, 400);
  EXPECT_FALSE(setpoints.take(500ms).has_value());

  const std::string err = m.err();
  EXPECT_NE(err.find("operator command client=127.0.0.1:"), std::string::npos) << err;
  for (const char* a : {"action=ACTION_SET_STATION", "action=ACTION_SWITCH_SCHEME",
                        "action=ACTION_BREAK_AWAY", "action=ACTION_APPROACH"}) {
    EXPECT_NE(err.find(a), std::string::npos) << a << "\n" << err;
  }
}

TEST(MonitorWeb, AcknowledgementIsSharedByEveryConsole) {
  Monitor m("ack", {});
  // No leader at all: report_gap is raised stale_after_s (1 scenario s) after the start.
  SseClient first(m.port());
  const auto raised = first.wait_for(
      [](const SseEvent& e) {
        if (!is_alarms(e)) return false;
        const auto a = alarm_in(e.data, "report_gap");
        return a && (*a)["active"] == true && (*a)["acked"] == false;
      },
      20s);
  ASSERT_TRUE(raised) << m.err();
  EXPECT_EQ((*alarm_in(raised->data, "report_gap"))["kind"], "report_gap");

  const auto ack = m.post("/api/alarms/ack", R"({"id": "report_gap"})");
  ASSERT_TRUE(ack);
  ASSERT_EQ(ack->status, 200) << ack->body;
  EXPECT_EQ(json::parse(ack->body)["acked"], true);

  const auto acked = [](const SseEvent& e) {
    if (!is_alarms(e)) return false;
    const auto a = alarm_in(e.data, "report_gap");
    return a && (*a)["acked"] == true && (*a)["active"] == true && (*a)["acked_at_t_s"].is_number();
  };
  SseClient second(m.port());  // opened after the acknowledgement
  EXPECT_TRUE(second.wait_for(acked, 10s)) << m.err();
  EXPECT_TRUE(first.wait_for(acked, 10s)) << m.err();
  // Again: already acknowledged, still 200; an id that is not listed: 404.
  const auto again = m.post("/api/alarms/ack", R"({"id": "report_gap"})");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(json::parse(again->body)["already"], true);
  EXPECT_NE(m.err().find("operator ack client=127.0.0.1:"), std::string::npos) << m.err();
}

TEST(MonitorWeb, AConsoleThatStopsReadingStallsNeitherTheMonitorNorTheOthers) {
  Monitor m("stall", {.token = true, .extra = {"--http-write-timeout-s", "2"}});
  SseClient reader(m.port());
  std::size_t at = 0;
  ASSERT_TRUE(reader.wait_for(is_state, 10s, at)) << m.err();

  const std::size_t lines_before = status_lines(m.status_path()).size();
  const auto t0 = Clock::now();
  const StalledConsole stalled(m.port());
  ASSERT_TRUE(m.process().wait_for_stderr("sse client opened client=" + stalled.client(), 10s))
      << m.err();
  // Its socket fills; a write to it then blocks; after the write timeout the server closes it.
  const bool closed = m.process().wait_for_stderr(
      "sse client closed client=" + stalled.client() + " reason=write_timeout", 60s);
  const double window_s = seconds_since(t0);
  ASSERT_TRUE(closed) << m.err();

  // Meanwhile the reading console got every state on time ...
  std::vector<SseEvent> states;
  for (const SseEvent& e : reader.events()) {
    if (is_state(e) && e.at >= t0) states.push_back(e);
  }
  ASSERT_GE(states.size(), 2U);
  double max_gap_s = 0.0;
  for (std::size_t i = 1; i < states.size(); ++i) {
    max_gap_s =
        std::max(max_gap_s, std::chrono::duration<double>(states[i].at - states[i - 1].at).count());
  }
  EXPECT_LT(max_gap_s, 1.0) << "the reading console waited on the stalled one";
  EXPECT_GE(static_cast<double>(states.size()), 0.6 * window_s / 0.1)
      << states.size() << " states in " << window_s << " s";
  // ... and so did the JSON Lines stream: one line per scenario second (0.1 wall s), no gap.
  const std::vector<json> lines = status_lines(m.status_path());
  ASSERT_GT(lines.size(), lines_before + static_cast<std::size_t>(0.6 * window_s / 0.1))
      << "status lines stopped while a console stalled";
  double max_step_s = 0.0;
  for (std::size_t i = lines_before + 1; i < lines.size(); ++i) {
    max_step_s =
        std::max(max_step_s, lines[i]["t_s"].get<double>() - lines[i - 1]["t_s"].get<double>());
  }
  EXPECT_LE(max_step_s, 3.0 + 1e-6) << "a status line was skipped (the loop stalled)";
  // The reading console is still live after the other was closed.
  EXPECT_TRUE(reader.wait_for(is_state, 5s, at));
  std::cout << "stalled console closed after " << window_s << " s; reader got " << states.size()
            << " states, max gap " << max_gap_s << " s\n";
}

TEST(MonitorWeb, TooManyConsolesGet503AndSigtermEndsEverythingQuickly) {
  Monitor m("cap", {.token = true, .extra = {"--max-consoles", "3"}});
  SseClient a(m.port());
  SseClient b(m.port());
  ASSERT_TRUE(a.wait_for(is_state, 10s)) << m.err();
  ASSERT_TRUE(b.wait_for(is_state, 10s)) << m.err();
  const StalledConsole stalled(m.port());  // the third: open, never read
  ASSERT_TRUE(m.process().wait_for_stderr("streams=3", 10s)) << m.err();
  {
    SseClient fourth(m.port());
    const std::optional<int> status = fourth.wait_ended(10s);
    ASSERT_TRUE(status) << m.err();
    EXPECT_EQ(*status, 503);
  }
  ASSERT_TRUE(m.process().wait_for_stderr("too many event streams: 3 open, at most 3", 10s))
      << m.err();
  // SIGTERM: the server stops, the streams end (the stalled one too), the monitor exits.
  const auto t0 = Clock::now();
  m.process().signal(SIGTERM);
  const std::optional<int> code = m.process().wait(10s);
  ASSERT_TRUE(code) << "no exit within 10 s of SIGTERM\n" << m.err();
  EXPECT_EQ(*code, 0) << m.err();
  EXPECT_LT(seconds_since(t0), 3.0) << m.err();
  EXPECT_TRUE(a.wait_ended(5s));
  EXPECT_TRUE(b.wait_ended(5s));
  const std::string err = m.err();
  EXPECT_NE(err.find("reason=shutdown"), std::string::npos) << err;
  EXPECT_NE(err.find("stopped reason=signal"), std::string::npos) << err;
  EXPECT_NE(err.find("consoles_opened=3"), std::string::npos) << err;
}

TEST(MonitorWeb, BadConsoleOptionsExitOneNamingThem) {
  const fs::path dir = scratch("bad_options");
  const fs::path short_token = dir / "short_token";
  std::ofstream(short_token) << "abc\n";
  // A port that is taken (by this test).
  const int busy = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(::bind(busy, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  ASSERT_EQ(::listen(busy, 1), 0);
  socklen_t len = sizeof(a);
  ::getsockname(busy, reinterpret_cast<sockaddr*>(&a), &len);
  const std::string busy_port = std::to_string(ntohs(a.sin_port));
  struct Case {
    std::vector<std::string> args;
    std::string want;
  };
  const std::vector<Case> cases = {
      {{"--operator-token-file", (dir / "missing").string()}, (dir / "missing").string()},
      {{"--operator-token-file", short_token.string()}, short_token.string()},
      {{"--web-root", (dir / "no_site").string()}, (dir / "no_site" / "index.html").string()},
      {{"--http-port", busy_port}, "port " + busy_port},
      {{"--http-port", "70000"}, "--http-port"},
      {{"--web-period-s", "0"}, "--web-period-s"},
      {{"--http", "maybe"}, "--http"},
      {{"--audit-log", "/proc/no-such-dir/monitor.audit.jsonl"},
       "/proc/no-such-dir/monitor.audit.jsonl"},
  };
  int i = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.want);
    std::vector<std::string> args = {ALONGSIDE_MONITOR_BIN, "--domain",
                                     std::to_string(testing::test_domain()), "--duration-s", "0.1"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    testing::Process p(args, dir / ("out_" + std::to_string(i++)));
    const std::optional<int> code = p.wait(30s);
    ASSERT_TRUE(code);
    EXPECT_EQ(*code, 1) << p.stderr_text();
    EXPECT_NE(p.stderr_text().find(c.want), std::string::npos) << p.stderr_text();
  }
  ::close(busy);
  // --http off: no server, the terminal mode as before.
  testing::Process off(
      {ALONGSIDE_MONITOR_BIN, "--domain", std::to_string(testing::test_domain()), "--duration-s",
       "0.5", "--http", "off", "--web-root", (dir / "no_site").string()},
      dir / "out_off");
  const std::optional<int> code = off.wait(30s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 0) << off.stderr_text();
  EXPECT_EQ(off.stderr_text().find("console listening"), std::string::npos);
}

TEST(MonitorWeb, HelpListsTheConsoleOptions) {
  testing::Process p({ALONGSIDE_MONITOR_BIN, "--help"}, scratch("help"));
  const std::optional<int> code = p.wait(30s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 0);
  const std::string out = p.stdout_text();
  for (const char* option : {"--http",
                             "--http-bind",
                             "--http-port",
                             "--http-url-file",
                             "--web-root",
                             "--web-period-s",
                             "--max-consoles",
                             "--http-write-timeout-s",
                             "--operator-token-file",
                             "--cpa-min-m",
                             "--tcpa-max-s",
                             "--saturation-alarm-s",
                             "--alarm-hold-s",
                             "--max-vessels",
                             "--vessel-timeout-s",
                             "ALONGSIDE_OPERATOR_TOKEN",
                             "--audit-log",
                             "--security-dir",
                             "--identity",
                             "--insecure"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from\n" << out;
  }
}

}  // namespace
}  // namespace alongside
