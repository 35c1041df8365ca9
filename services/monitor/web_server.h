#pragma once
// The fleet console's HTTP server (docs/console.md): static files from the web root, the JSON
// API and the Server-Sent Events stream, on cpp-httplib (Debian's libcpp-httplib-dev). No DDS
// and no monitor logic: the monitor's main loop hands in ready JSON strings (set_hello,
// publish_state, publish_fleet) and two POST handlers do the rest.
//
//   GET  /, /index.html, /<file>     static files under web_root (content type by extension, no
//                                    directory listing, nothing outside the root)
//   GET  /api/hello | state | fleet  the newest JSON of each (503 before the first)
//   GET  /api/events                 SSE: "retry:" line, event hello, the newest state and
//                                    fleet, then every published state and fleet; a comment
//                                    line (": heartbeat") after heartbeat_s without an event
//   POST /api/command, /api/alarms/ack, /api/login   Content-Type application/json, at most
//                                    max_body_bytes, Authorization: Bearer <token>; then the
//                                    handler (login without one: 200 {"ok": true}). The header
//                                    X-Alongside-Login (the id a login answered) is passed on.
// Refusals: 401 no token, 403 wrong token or read-only, 404 unknown path, 405 known path with a
// wrong method, 413 body too large, 415 not JSON, 503 too many event streams; each with a JSON
// body {"error": "..."} and a warn log line (client address, method, path, status, reason) at a
// limited rate (a burst of kRefusalLogBurst, then kRefusalLogPerS per second; what was not
// logged is counted in the next line). A POST the server refuses itself (token, content type,
// size) is also handed to the refusal hook (the monitor's audit log), never rate-limited.
//
// Threads: httplib's accept loop on a thread of its own, and a pool of worker_threads workers
// (new_task_queue) that serve one connection each at a time. An SSE stream holds its worker for
// its whole life, reading from its own bounded queue (sse_queue_events; when full the oldest
// event is dropped and counted): publish_*() only appends to the queues and never waits on a
// socket, so a client that stops reading stalls neither the caller nor the other clients. A
// write that cannot go out within write_timeout_s (SO_SNDTIMEO on the sockets) closes that
// stream, logged with what it was sent and dropped. At most max_sse_clients streams at once.
// stop() ends every stream (one blocked in a write too: its socket, found among the process's
// descriptors by its addresses when the stream opened, is shut down), stops the server and
// joins the threads (idle keep-alive connections end within keep_alive_s).

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace httplib {
class Server;
}

namespace alongside::monitor {

inline constexpr std::size_t kRefusalLogBurst = 20;
inline constexpr double kRefusalLogPerS = 2.0;

struct WebServerConfig {
  std::string bind_host = "127.0.0.1";  ///< IPv4/IPv6 address or host name to listen on
  int port = 8080;                      ///< TCP port; 0: an ephemeral one (see port())
  std::filesystem::path web_root;       ///< the site directory; must hold index.html
  /// The operator token; nullopt: read-only (403 for every POST).
  std::optional<std::string> operator_token;
  /// Why the console is read-only when there is no token (the 403's "read-only console: ...").
  std::string read_only_reason = "the monitor has no operator token configured";
  std::size_t max_body_bytes = 4096;  ///< larger POST bodies get 413
  std::size_t max_sse_clients = 16;   ///< more concurrent /api/events streams get 503
  std::size_t sse_queue_events = 64;  ///< events queued per stream before the oldest is dropped
  /// Workers for connections; 0: max_sse_clients + 16 (the streams, plus the page's requests).
  std::size_t worker_threads = 0;
  double write_timeout_s = 5.0;  ///< a socket write that waits longer closes the connection
  /// SO_SNDBUF of the connections, bytes (Linux doubles it; 0: the kernel's autotuning, which
  /// lets a client that stops reading soak up megabytes before its stream is seen to stall).
  /// The default holds a 1,000-vessel fleet event with room to spare.
  std::size_t send_buffer_bytes = 256 * 1024;
  double read_timeout_s = 2.0;  ///< a request that stalls longer than this between reads
  double keep_alive_s = 1.0;    ///< idle keep-alive connections close after this
  double heartbeat_s = 5.0;     ///< SSE comment line after this long without an event
  int retry_ms = 2000;          ///< the SSE "retry:" the browser waits before reconnecting
};

/// Throws std::invalid_argument naming the field: port outside [0, 65535], an empty bind host,
/// web_root without a regular file index.html (the message names the path), zero limits, or
/// non-positive / non-finite times.
void check(const WebServerConfig& config);

/// A POST that passed the server's checks (method, path, size, content type, token).
struct PostRequest {
  std::string client;  ///< "address:port" of the peer
  std::string body;
  std::string login_id;  ///< the X-Alongside-Login header (printable, at most 32), "" if none
};
/// A POST the server refused before any handler (for the audit log).
struct PostRefusal {
  std::string path;      ///< "/api/command", "/api/alarms/ack" or "/api/login"
  std::string client;    ///< "address:port"
  std::string login_id;  ///< as in PostRequest
  int status = 0;        ///< 401, 403, 413, 415
  std::string reason;    ///< "no_token", "wrong_token", "read_only", "not_json", "body_too_large"
  std::string message;   ///< the refusal's error text
};
using RefusalHook = std::function<void(const PostRefusal&)>;
/// A handler's answer: the status and a JSON body.
struct Reply {
  int status = 200;
  std::string json;
};
using PostHandler = std::function<Reply(const PostRequest&)>;

/// Counts for logs and tests.
struct WebServerStats {
  std::uint64_t requests = 0;            ///< every response written (any status)
  std::uint64_t refusals = 0;            ///< responses with status >= 400
  std::uint64_t sse_opened = 0;          ///< event streams accepted
  std::uint64_t sse_closed = 0;          ///< event streams ended (any reason)
  std::uint64_t sse_write_timeouts = 0;  ///< of which closed after a write timeout
  std::uint64_t sse_dropped = 0;         ///< events dropped from full stream queues
  std::size_t sse_clients = 0;           ///< event streams open now
};

/// The HTTP server. Construct (checks the config), bind() (start-up errors before anything
/// else starts), start() (serves), publish_*() from any thread, stop() (or destroy).
class WebServer {
 public:
  /// @throws std::invalid_argument (check()).
  /// @param login POST /api/login once the token passed (empty: 200 {"ok": true}).
  WebServer(WebServerConfig config, PostHandler command, PostHandler ack, PostHandler login = {});
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  /// Binds the listening socket (SO_REUSEADDR, not SO_REUSEPORT: a second server on the same
  /// port fails here). @throws std::runtime_error naming host, port and the reason.
  void bind();
  /// Starts the accept loop (bind() first if not yet) and returns once it is accepting.
  /// @throws std::runtime_error if it does not start within 5 s.
  void start();
  /// Ends every event stream, stops the server and joins its threads. Idempotent.
  void stop();

  /// The bound port (after bind()).
  int port() const { return port_; }
  /// "http://HOST:PORT/" ([HOST] for IPv6) after bind().
  std::string url() const;

  /// Makes the console read-only for `reason` (drops the token): before start() only.
  void set_read_only(std::string reason);
  /// Called (on a worker thread) for every POST the server refuses itself; before start().
  void set_refusal_hook(RefusalHook hook);

  /// The hello object (once, before start(); each new stream begins with it).
  void set_hello(std::string json);
  /// A new state / fleet object: becomes GET /api/state / fleet's answer and is queued on
  /// every open event stream. Never blocks on a socket.
  void publish_state(std::string json);
  void publish_fleet(std::string json);
  /// A changed alarm list (the `alarms` event, GET /api/alarms); each new stream gets the
  /// newest after hello, state and fleet.
  void publish_alarms(std::string json);

  WebServerStats stats() const;

 private:
  struct Event;
  struct Stream;
  class RefusalLog;

  void install_routes();
  void publish(const char* name, std::string json, std::shared_ptr<const Event>& newest);
  std::shared_ptr<const Event> newest(std::shared_ptr<const Event> WebServer::*slot) const;

  WebServerConfig config_;
  PostHandler command_, ack_, login_;
  RefusalHook refusal_hook_;
  std::unique_ptr<httplib::Server> server_;
  std::unique_ptr<RefusalLog> refusal_log_;
  std::thread listener_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> listener_done_{false};
  bool bound_ = false, started_ = false, stopped_ = false;
  int port_ = 0;

  mutable std::mutex events_mutex_;  ///< the newest events and the stream list
  std::shared_ptr<const Event> hello_, state_, fleet_, alarms_;
  std::vector<std::shared_ptr<Stream>> streams_;

  std::atomic<std::uint64_t> requests_{0}, refusals_{0}, sse_opened_{0}, sse_closed_{0},
      sse_write_timeouts_{0}, sse_dropped_{0};
};

}  // namespace alongside::monitor
