#include "services/monitor/web_server.h"

// clang-format off
// Before httplib.h, which includes <resolv.h>: its _res macro breaks Eigen (operator_command.h
// includes it through control/reference_vehicle.h).
#include "services/monitor/operator_command.h"
// clang-format on

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <system_error>
#include <utility>

namespace alongside::monitor {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

constexpr const char* kJson = "application/json";

std::string error_body(std::string_view message) {
  return json{{"error", std::string(message)}}.dump();
}

/// A request path, method or reason fit for one log line: control characters replaced, at most
/// `max` characters.
std::string printable(std::string_view s, std::size_t max = 200) {
  std::string out;
  out.reserve(std::min(s.size(), max));
  for (const char c : s.substr(0, max)) {
    const auto u = static_cast<unsigned char>(c);
    out.push_back(u < 0x20 || u == 0x7f ? '?' : c == '"' ? '\'' : c);
  }
  if (s.size() > max) out += "...";
  return out;
}

std::string client_of(const httplib::Request& req) {
  if (req.remote_addr.empty()) return "unknown";  // refused before httplib read the address
  return req.remote_addr + ":" + std::to_string(req.remote_port);
}

timeval to_timeval(double s) {
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(std::floor(s));
  tv.tv_usec = static_cast<suseconds_t>(std::llround((s - std::floor(s)) * 1e6));
  if (tv.tv_usec >= 1'000'000) {
    ++tv.tv_sec;
    tv.tv_usec -= 1'000'000;
  }
  return tv;
}

/// "event: NAME\ndata: LINE\n...\n\n" (one data line per line of the payload).
std::string sse_frame(const char* name, const std::string& payload) {
  std::string f;
  f.reserve(payload.size() + 32);
  f += "event: ";
  f += name;
  f += '\n';
  std::size_t start = 0;
  for (;;) {
    const std::size_t nl = payload.find('\n', start);
    f += "data: ";
    f.append(payload, start, nl == std::string::npos ? std::string::npos : nl - start);
    f += '\n';
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  f += '\n';
  return f;
}

/// The accepted socket of the connection whose peer is (remote_addr, remote_port) and whose
/// local port is local_port, found among this process's descriptors; -1 if none matches.
int find_connection_fd(const std::string& remote_addr, int remote_port, int local_port) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc/self/fd", ec)) {
    int fd = -1;
    try {
      fd = std::stoi(e.path().filename().string());
    } catch (const std::exception&) {
      continue;
    }
    sockaddr_storage peer{}, local{};
    socklen_t peer_len = sizeof(peer), local_len = sizeof(local);
    if (::getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &peer_len) != 0) continue;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &local_len) != 0) continue;
    char host[INET6_ADDRSTRLEN] = {0};
    int pport = -1, lport = -1;
    if (peer.ss_family == AF_INET) {
      const auto* p = reinterpret_cast<const sockaddr_in*>(&peer);
      ::inet_ntop(AF_INET, &p->sin_addr, host, sizeof(host));
      pport = ntohs(p->sin_port);
      lport = ntohs(reinterpret_cast<const sockaddr_in*>(&local)->sin_port);
    } else if (peer.ss_family == AF_INET6) {
      const auto* p = reinterpret_cast<const sockaddr_in6*>(&peer);
      ::inet_ntop(AF_INET6, &p->sin6_addr, host, sizeof(host));
      pport = ntohs(p->sin6_port);
      lport = ntohs(reinterpret_cast<const sockaddr_in6*>(&local)->sin6_port);
    } else {
      continue;
    }
    if (pport == remote_port && lport == local_port && remote_addr == host) return fd;
  }
  return -1;
}

/// The connection (peer address and port) whose request body was cut short on this worker
/// thread: the logger, which httplib calls once the response is written, shuts it for writing
/// so that it ends there (the rest of the body would otherwise be read as the next request).
thread_local std::optional<std::pair<std::string, int>> t_end_connection;

void end_after_response(const httplib::Request& req) {
  t_end_connection = std::pair{req.remote_addr, req.remote_port};
}

/// From the logger: ends the connection of `req` if end_after_response() asked for it.
void end_connection_if_asked(const httplib::Request& req) {
  if (!t_end_connection) return;
  const auto [addr, port] = *std::exchange(t_end_connection, std::nullopt);
  if (addr != req.remote_addr || port != req.remote_port) return;
  const int fd = find_connection_fd(req.remote_addr, req.remote_port, req.local_port);
  if (fd >= 0) ::shutdown(fd, SHUT_WR);  // FIN after the response; httplib then closes it
}

/// Reads the body through `reader` into `body`, at most `max` bytes (a multipart body's parts
/// are read, not kept). @return false when it is larger or could not be read; the connection
/// then ends after the response (end_after_response).
bool read_body(const httplib::Request& req, const httplib::ContentReader& reader, std::size_t max,
               std::string& body) {
  bool too_big = false;
  const auto take = [&](const char* data, std::size_t n) {
    if (body.size() + n > max) {
      too_big = true;
      return false;
    }
    body.append(data, n);
    return true;
  };
  const bool ok = req.is_multipart_form_data()
                      ? reader([](const httplib::MultipartFormData&) { return true; }, take)
                      : reader(take);
  if (!ok || too_big) {
    end_after_response(req);
    return false;
  }
  return true;
}

/// read_body() into nothing: the body of a request that is refused anyway.
void discard_body(const httplib::Request& req, const httplib::ContentReader& reader,
                  std::size_t max) {
  std::string ignored;
  (void)read_body(req, reader, max, ignored);
}

/// The request's media type, lower case, without parameters ("" when absent).
std::string media_type(const httplib::Request& req) {
  std::string media = req.get_header_value("Content-Type");
  media = media.substr(0, media.find(';'));
  media.erase(std::remove_if(media.begin(), media.end(),
                             [](char c) { return std::isspace(static_cast<unsigned char>(c)); }),
              media.end());
  std::transform(media.begin(), media.end(), media.begin(), [](char c) {
    return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  });
  return media;
}

}  // namespace

// ---- check --------------------------------------------------------------------------------------

void check(const WebServerConfig& c) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (c.bind_host.empty()) bad("web server: bind host is empty");
  if (c.port < 0 || c.port > 65535) {
    bad("web server: port " + std::to_string(c.port) + " outside [0, 65535]");
  }
  const fs::path index = c.web_root / "index.html";
  std::error_code ec;
  if (c.web_root.empty() || !fs::is_regular_file(index, ec)) {
    bad("web root " + (c.web_root.empty() ? std::string("(empty)") : c.web_root.string()) +
        ": no index.html (" + index.string() +
        " is missing; build the alongside_console_assets target or give --web-root)");
  }
  if (c.max_body_bytes == 0) bad("web server: max_body_bytes is 0");
  if (c.max_sse_clients == 0) bad("web server: max_sse_clients is 0");
  if (c.sse_queue_events == 0) bad("web server: sse_queue_events is 0");
  if (c.send_buffer_bytes > (std::size_t{1} << 28)) {
    bad("web server: send_buffer_bytes = " + std::to_string(c.send_buffer_bytes) +
        ": expected at most 2^28");
  }
  const std::pair<const char*, double> times[] = {{"write_timeout_s", c.write_timeout_s},
                                                  {"read_timeout_s", c.read_timeout_s},
                                                  {"keep_alive_s", c.keep_alive_s},
                                                  {"heartbeat_s", c.heartbeat_s}};
  for (const auto& [name, value] : times) {
    if (!std::isfinite(value) || value <= 0.0 || value > 3600.0) {
      bad(std::string("web server: ") + name + " = " + std::to_string(value) +
          ": expected (0, 3600] s");
    }
  }
  if (c.retry_ms <= 0)
    bad("web server: retry_ms = " + std::to_string(c.retry_ms) + ": expected > 0");
}

// ---- internals ----------------------------------------------------------------------------------

struct WebServer::Event {
  std::string json;   ///< the object as GET /api/<name> serves it
  std::string frame;  ///< the same as one SSE event
};

/// One open /api/events stream (its worker thread reads, publish() writes).
struct WebServer::Stream {
  std::string client;
  int fd = -1;  ///< its socket, to shut down at stop() (-1: not found)
  Clock::time_point opened = Clock::now();
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<std::shared_ptr<const Event>> queue;
  bool started = false;  ///< the "retry:" line is out
  bool closing = false;  ///< stop(): end at the next wake-up
  std::uint64_t sent = 0, dropped = 0;
  std::string close_reason = "disconnected";
};

/// The warn lines of refusals, at most a burst of kRefusalLogBurst and kRefusalLogPerS per
/// second after it; the next line logged says how many were not.
class WebServer::RefusalLog {
 public:
  void log(const std::string& line) {
    std::uint64_t skipped = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const Clock::time_point now = Clock::now();
      tokens_ = std::min(
          static_cast<double>(kRefusalLogBurst),
          tokens_ + kRefusalLogPerS * std::chrono::duration<double>(now - refilled_).count());
      refilled_ = now;
      if (tokens_ < 1.0) {
        ++not_logged_;
        return;
      }
      tokens_ -= 1.0;
      skipped = std::exchange(not_logged_, 0);
    }
    if (skipped > 0) {
      spdlog::warn("{} (refusals_not_logged_before={})", line, skipped);
    } else {
      spdlog::warn("{}", line);
    }
  }

 private:
  std::mutex mutex_;
  double tokens_ = static_cast<double>(kRefusalLogBurst);
  Clock::time_point refilled_ = Clock::now();
  std::uint64_t not_logged_ = 0;
};

// ---- WebServer ----------------------------------------------------------------------------------

WebServer::WebServer(WebServerConfig config, PostHandler command, PostHandler ack,
                     PostHandler login)
    : config_(std::move(config)),
      command_(std::move(command)),
      ack_(std::move(ack)),
      login_(std::move(login)),
      server_(std::make_unique<httplib::Server>()),
      refusal_log_(std::make_unique<RefusalLog>()) {
  check(config_);
  if (config_.worker_threads == 0) config_.worker_threads = config_.max_sse_clients + 16;
  install_routes();
}

WebServer::~WebServer() { stop(); }

void WebServer::install_routes() {
  httplib::Server& s = *server_;
  const std::size_t workers = config_.worker_threads;
  s.new_task_queue = [workers] { return new httplib::ThreadPool(workers); };
  const timeval write_tv = to_timeval(config_.write_timeout_s);
  const int send_buffer = static_cast<int>(config_.send_buffer_bytes);
  s.set_socket_options([write_tv, send_buffer](socket_t sock) {
    // SO_REUSEADDR (a restart binds over TIME_WAIT), never SO_REUSEPORT (httplib's default:
    // a second monitor on the port would share it silently). The accepted sockets inherit
    // SO_SNDTIMEO (a blocked send() gives up after the write timeout) and SO_SNDBUF (what a
    // client that stops reading can hold in the kernel before its writes block).
    const int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    ::setsockopt(sock, SOL_SOCKET, SO_SNDTIMEO, &write_tv, sizeof(write_tv));
    if (send_buffer > 0) {
      ::setsockopt(sock, SOL_SOCKET, SO_SNDBUF, &send_buffer, sizeof(send_buffer));
    }
  });
  s.set_payload_max_length(config_.max_body_bytes);
  s.set_write_timeout(write_tv.tv_sec, write_tv.tv_usec);
  const timeval read_tv = to_timeval(config_.read_timeout_s);
  s.set_read_timeout(read_tv.tv_sec, read_tv.tv_usec);
  s.set_keep_alive_timeout(static_cast<time_t>(std::max(1.0, std::ceil(config_.keep_alive_s))));
  s.set_keep_alive_max_count(100);
  s.set_tcp_nodelay(true);

  // Static files: the site, with content types for what it holds (charset for text).
  const std::pair<const char*, const char*> types[] = {{"html", "text/html; charset=utf-8"},
                                                       {"js", "text/javascript; charset=utf-8"},
                                                       {"mjs", "text/javascript; charset=utf-8"},
                                                       {"css", "text/css; charset=utf-8"},
                                                       {"json", "application/json"},
                                                       {"map", "application/json"},
                                                       {"svg", "image/svg+xml"},
                                                       {"png", "image/png"},
                                                       {"ico", "image/x-icon"},
                                                       {"txt", "text/plain; charset=utf-8"},
                                                       {"woff2", "font/woff2"}};
  for (const auto& [ext, mime] : types) s.set_file_extension_and_mimetype_mapping(ext, mime);
  if (!s.set_mount_point("/", config_.web_root.string(),
                         {{"Cache-Control", "no-cache"}, {"X-Content-Type-Options", "nosniff"}})) {
    throw std::invalid_argument("web root " + config_.web_root.string() + ": not a directory");
  }

  const auto json_reply = [](httplib::Response& res, int status, const std::string& body) {
    res.status = status;
    res.set_header("Cache-Control", "no-store");
    res.set_content(body, kJson);
  };
  const auto refuse = [json_reply](httplib::Response& res, int status, std::string_view why) {
    json_reply(res, status, error_body(why));
  };

  // GET /api/hello | state | fleet: the newest object.
  const auto serve = [this, refuse, json_reply](std::shared_ptr<const Event> WebServer::*slot,
                                                const char* name) {
    return [this, refuse, json_reply, slot, name](const httplib::Request&, httplib::Response& res) {
      const std::shared_ptr<const Event> e = newest(slot);
      if (!e) {
        refuse(res, 503, std::string("no ") + name + " yet");
        return;
      }
      json_reply(res, 200, e->json);
    };
  };
  s.Get("/api/hello", serve(&WebServer::hello_, "hello"));
  s.Get("/api/state", serve(&WebServer::state_, "state"));
  s.Get("/api/fleet", serve(&WebServer::fleet_, "fleet"));
  s.Get("/api/alarms", serve(&WebServer::alarms_, "alarms"));

  // GET /api/events: one SSE stream, on this worker thread for its whole life.
  s.Get("/api/events", [this, refuse](const httplib::Request& req, httplib::Response& res) {
    auto stream = std::make_shared<Stream>();
    stream->client = client_of(req);
    // Its socket, for stop() (outside the lock: publish() must not wait on a /proc scan).
    stream->fd = find_connection_fd(req.remote_addr, req.remote_port, req.local_port);
    std::size_t open = 0;
    {
      std::lock_guard<std::mutex> lock(events_mutex_);
      if (stopping_) {
        refuse(res, 503, "the server is stopping");
        return;
      }
      if (streams_.size() >= config_.max_sse_clients) {
        refuse(res, 503,
               "too many event streams: " + std::to_string(streams_.size()) + " open, at most " +
                   std::to_string(config_.max_sse_clients));
        return;
      }
      for (const auto* slot : {&hello_, &state_, &fleet_, &alarms_}) {
        if (*slot) stream->queue.push_back(*slot);
      }
      streams_.push_back(stream);
      open = streams_.size();
    }
    ++sse_opened_;
    spdlog::info("sse client opened client={} streams={}", stream->client, open);
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    const auto heartbeat = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(config_.heartbeat_s));
    const double write_timeout_s = config_.write_timeout_s;
    const int retry_ms = config_.retry_ms;
    res.set_chunked_content_provider(
        "text/event-stream",
        [stream, heartbeat, write_timeout_s, retry_ms](std::size_t, httplib::DataSink& sink) {
          std::string out;
          std::uint64_t events = 0;
          {
            std::unique_lock<std::mutex> lock(stream->mutex);
            if (!stream->started) {
              stream->started = true;
              out = "retry: " + std::to_string(retry_ms) + "\n\n";
            } else {
              stream->ready.wait_for(lock, heartbeat,
                                     [&] { return stream->closing || !stream->queue.empty(); });
            }
            if (stream->closing) {
              stream->close_reason = "shutdown";
              return false;
            }
            for (; !stream->queue.empty(); stream->queue.pop_front(), ++events) {
              out += stream->queue.front()->frame;
            }
          }
          if (out.empty()) out = ": heartbeat\n\n";
          const Clock::time_point t0 = Clock::now();
          if (!sink.write(out.data(), out.size())) {
            const double took_s = std::chrono::duration<double>(Clock::now() - t0).count();
            std::lock_guard<std::mutex> lock(stream->mutex);
            if (stream->closing) {
              stream->close_reason = "shutdown";
            } else if (took_s >= 0.8 * write_timeout_s) {
              stream->close_reason = "write_timeout";
            }
            return false;
          }
          std::lock_guard<std::mutex> lock(stream->mutex);
          stream->sent += events;
          return true;
        },
        [this, stream](bool) {
          std::size_t still_open = 0;
          {
            std::lock_guard<std::mutex> lock(events_mutex_);
            streams_.erase(std::remove(streams_.begin(), streams_.end(), stream), streams_.end());
            still_open = streams_.size();
          }
          ++sse_closed_;
          std::string reason;
          std::uint64_t sent = 0, dropped = 0;
          {
            std::lock_guard<std::mutex> lock(stream->mutex);
            reason = stream->close_reason;
            sent = stream->sent;
            dropped = stream->dropped;
          }
          const double open_s =
              std::chrono::duration<double>(Clock::now() - stream->opened).count();
          if (reason == "write_timeout") {
            ++sse_write_timeouts_;
            spdlog::warn(
                "sse client closed client={} reason=write_timeout (not reading for {} s) "
                "events_sent={} events_dropped={} open_s={:.1f} streams={}",
                stream->client, config_.write_timeout_s, sent, dropped, open_s, still_open);
          } else {
            spdlog::info(
                "sse client closed client={} reason={} events_sent={} events_dropped={} "
                "open_s={:.1f} streams={}",
                stream->client, reason, sent, dropped, open_s, still_open);
          }
        });
  });

  // POST /api/command and /api/alarms/ack: token, content type, body size, then the handler.
  // Registered twice: with a content reader (a request with a body: httplib leaves reading it
  // to us, so a chunked body is cut at max_body_bytes; httplib's own reading bounds only a
  // Content-Length) and plain (a request without one).
  const std::size_t max_body = config_.max_body_bytes;
  const auto post = [this, refuse, json_reply, max_body](const std::string& path,
                                                         const PostHandler* handler) {
    const auto serve_post = [this, refuse, json_reply, max_body, handler, path](
                                const httplib::Request& req, httplib::Response& res,
                                const httplib::ContentReader* reader) {
      const std::string login_id = printable(req.get_header_value("X-Alongside-Login"), 32);
      // A refusal of the server's own: the answer, and the hook (the audit log).
      const auto refuse_post = [&](int status, const char* reason, const std::string& message) {
        refuse(res, status, message);
        if (refusal_hook_) {
          refusal_hook_(PostRefusal{path, client_of(req), login_id, status, reason, message});
        }
      };
      switch (authorize(req.get_header_value("Authorization"), config_.operator_token)) {
        case Authorization::kOk:
          break;
        case Authorization::kReadOnly:
          if (reader) discard_body(req, *reader, max_body);
          refuse_post(403, "read_only", "read-only console: " + config_.read_only_reason);
          return;
        case Authorization::kMissing:
          if (reader) discard_body(req, *reader, max_body);
          res.set_header("WWW-Authenticate", "Bearer");
          refuse_post(401, "no_token", "operator token required (Authorization: Bearer <token>)");
          return;
        case Authorization::kWrong:
          if (reader) discard_body(req, *reader, max_body);
          refuse_post(403, "wrong_token", "wrong operator token");
          return;
      }
      const std::string media = media_type(req);
      if (media != kJson) {
        if (reader) discard_body(req, *reader, max_body);
        refuse_post(415, "not_json",
                    "Content-Type " +
                        (media.empty() ? std::string("missing") : "\"" + media + "\"") +
                        ": expected application/json");
        return;
      }
      std::string body = req.body;  // without a reader: empty (httplib read none)
      if (reader && !read_body(req, *reader, max_body, body)) {
        refuse_post(413, "body_too_large",
                    "body larger than " + std::to_string(max_body) + " bytes");
        return;
      }
      if (!*handler) {  // login without a handler: the token passed
        json_reply(res, 200, R"({"ok":true})");
        return;
      }
      const Reply reply = (*handler)(PostRequest{client_of(req), body, login_id});
      json_reply(res, reply.status, reply.json);
    };
    return std::pair{
        httplib::Server::HandlerWithContentReader(
            [serve_post](const httplib::Request& req, httplib::Response& res,
                         const httplib::ContentReader& reader) { serve_post(req, res, &reader); }),
        httplib::Server::Handler([serve_post](const httplib::Request& req, httplib::Response& res) {
          serve_post(req, res, nullptr);
        })};
  };
  for (const auto& [path, handler] :
       {std::pair{"/api/command", &command_}, std::pair{"/api/alarms/ack", &ack_},
        std::pair{"/api/login", &login_}}) {
    const auto [with_body, without_body] = post(path, handler);
    s.Post(path, with_body);
    s.Post(path, without_body);
  }

  // Known paths with another method: 405 (with Allow); anything else: 404.
  const auto allowed = [this](const std::string& path) -> std::string {
    if (path == "/api/hello" || path == "/api/state" || path == "/api/fleet" ||
        path == "/api/events") {
      return "GET, HEAD";
    }
    if (path == "/api/command" || path == "/api/alarms/ack" || path == "/api/login") {
      return "POST";
    }
    if (path.rfind("/api/", 0) == 0) return {};
    if (path == "/") return "GET, HEAD";
    const fs::path rel = fs::path(path).relative_path();
    for (const fs::path& part : rel) {
      if (part == "..") return {};
    }
    std::error_code ec;
    return fs::is_regular_file(config_.web_root / rel, ec) ? "GET, HEAD" : std::string();
  };
  const auto other_method = [allowed, refuse](const httplib::Request& req, httplib::Response& res) {
    const std::string allow = allowed(req.path);
    if (allow.empty()) {
      refuse(res, 404, "no such path");
      return;
    }
    res.set_header("Allow", allow);
    refuse(res, 405, "method " + req.method + " not allowed (allowed: " + allow + ")");
  };
  // The body of a refused request is read and dropped (up to max_body_bytes), so that the next
  // request on a keep-alive connection is not read from the middle of it.
  const httplib::Server::HandlerWithContentReader other_method_with_body =
      [other_method, max_body](const httplib::Request& req, httplib::Response& res,
                               const httplib::ContentReader& reader) {
        discard_body(req, reader, max_body);
        other_method(req, res);
      };
  s.Get("/api/command", other_method);
  s.Get("/api/alarms/ack", other_method);
  s.Get("/api/login", other_method);
  s.Post(".*", other_method_with_body);
  s.Put(".*", other_method_with_body);
  s.Patch(".*", other_method_with_body);
  s.Delete(".*", other_method_with_body);
  s.Post(".*", other_method);
  s.Put(".*", other_method);
  s.Patch(".*", other_method);
  s.Delete(".*", other_method);
  s.Options(".*", other_method);

  // Every response with status >= 400 (ours, and httplib's own 400 / 404 / 413 / 414): a JSON
  // body if it has none, and a rate-limited warn line.
  s.set_error_handler(httplib::Server::HandlerWithResponse(
      [this](const httplib::Request& req, httplib::Response& res) {
        ++refusals_;
        std::string reason;
        if (res.body.empty()) {
          switch (res.status) {
            case 404:
              reason = "no such path";
              break;
            case 413:
              reason = "body larger than " + std::to_string(config_.max_body_bytes) + " bytes";
              break;
            case 414:
              reason = "request URI too long";
              break;
            default:
              reason = "bad request";
              break;
          }
          res.set_header("Cache-Control", "no-store");
          res.set_content(error_body(reason), kJson);
        } else {
          const json j = json::parse(res.body, nullptr, false);
          reason = j.is_object() && j.contains("error") && j["error"].is_string()
                       ? j["error"].get<std::string>()
                       : std::string("(handler body)");
        }
        refusal_log_->log("http refused client=" + client_of(req) +
                          " method=" + printable(req.method, 16) + " path=\"" +
                          printable(req.path) + "\" status=" + std::to_string(res.status) +
                          " reason=\"" + printable(reason) + "\"");
        return httplib::Server::HandlerResponse::Handled;
      }));
  s.set_exception_handler(
      [refuse](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
          if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        refuse(res, 500, "internal error: " + what);
      });
  s.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    end_connection_if_asked(req);
    ++requests_;
    spdlog::debug("http client={} method={} path=\"{}\" status={} bytes={}", client_of(req),
                  printable(req.method, 16), printable(req.path), res.status, res.body.size());
  });
}

void WebServer::bind() {
  if (bound_) return;
  errno = 0;
  int port = -1;
  if (config_.port == 0) {
    port = server_->bind_to_any_port(config_.bind_host);
  } else if (server_->bind_to_port(config_.bind_host, config_.port)) {
    port = config_.port;
  }
  if (port <= 0) {
    const int err = errno;
    throw std::runtime_error(
        "cannot listen on " + config_.bind_host + " port " + std::to_string(config_.port) +
        (err != 0 ? std::string(": ") + std::strerror(err) : std::string(": address not usable")));
  }
  port_ = port;
  bound_ = true;
}

void WebServer::start() {
  if (started_) return;
  bind();
  listener_ = std::thread([this] {
    server_->listen_after_bind();
    listener_done_ = true;
  });
  started_ = true;
  const Clock::time_point until = Clock::now() + std::chrono::seconds(5);
  while (!server_->is_running()) {
    if (Clock::now() > until) {
      stop();
      throw std::runtime_error("the HTTP server on " + url() + " did not start within 5 s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void WebServer::stop() {
  if (stopped_) return;
  stopped_ = true;
  stopping_ = true;
  {
    // Wake every stream; shut down the sockets of the ones that may sit in a blocked write
    // (their descriptors are open while they are listed: the releaser unlists a stream before
    // httplib closes its socket).
    std::lock_guard<std::mutex> lock(events_mutex_);
    for (const std::shared_ptr<Stream>& st : streams_) {
      {
        std::lock_guard<std::mutex> slock(st->mutex);
        st->closing = true;
      }
      st->ready.notify_all();
      if (st->fd >= 0) ::shutdown(st->fd, SHUT_RDWR);
    }
  }
  if (started_) {
    // start() returns once the accept loop runs, unless it timed out: then wait for the
    // loop to come up (or the thread to end) before stopping it.
    while (!server_->is_running() && !listener_done_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    server_->stop();
    listener_.join();
  } else if (bound_) {
    server_->stop();
  }
}

std::string WebServer::url() const {
  const bool v6 = config_.bind_host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + config_.bind_host + "]" : config_.bind_host) + ":" +
         std::to_string(port_) + "/";
}

void WebServer::set_read_only(std::string reason) {
  if (started_) throw std::logic_error("WebServer::set_read_only after start()");
  config_.operator_token.reset();
  config_.read_only_reason = std::move(reason);
}

void WebServer::set_refusal_hook(RefusalHook hook) {
  if (started_) throw std::logic_error("WebServer::set_refusal_hook after start()");
  refusal_hook_ = std::move(hook);
}

void WebServer::set_hello(std::string json) {
  auto e = std::make_shared<const Event>(Event{json, sse_frame("hello", json)});
  std::lock_guard<std::mutex> lock(events_mutex_);
  hello_ = std::move(e);
}

void WebServer::publish_state(std::string json) { publish("state", std::move(json), state_); }
void WebServer::publish_fleet(std::string json) { publish("fleet", std::move(json), fleet_); }
void WebServer::publish_alarms(std::string json) { publish("alarms", std::move(json), alarms_); }

void WebServer::publish(const char* name, std::string json,
                        std::shared_ptr<const Event>& newest_slot) {
  std::string frame = sse_frame(name, json);
  auto e = std::make_shared<const Event>(Event{std::move(json), std::move(frame)});
  std::lock_guard<std::mutex> lock(events_mutex_);
  newest_slot = e;
  for (const std::shared_ptr<Stream>& st : streams_) {
    {
      std::lock_guard<std::mutex> slock(st->mutex);
      if (st->closing) continue;
      if (st->queue.size() >= config_.sse_queue_events) {
        st->queue.pop_front();
        ++st->dropped;
        ++sse_dropped_;
      }
      st->queue.push_back(e);
    }
    st->ready.notify_one();
  }
}

std::shared_ptr<const WebServer::Event> WebServer::newest(
    std::shared_ptr<const Event> WebServer::*slot) const {
  std::lock_guard<std::mutex> lock(events_mutex_);
  return this->*slot;
}

WebServerStats WebServer::stats() const {
  WebServerStats s;
  s.requests = requests_;
  s.refusals = refusals_;
  s.sse_opened = sse_opened_;
  s.sse_closed = sse_closed_;
  s.sse_write_timeouts = sse_write_timeouts_;
  s.sse_dropped = sse_dropped_;
  std::lock_guard<std::mutex> lock(events_mutex_);
  s.sse_clients = streams_.size();
  return s;
}

}  // namespace alongside::monitor
