#pragma once
// alongside-ais's sockets: plain POSIX sockets (non-blocking) for the gateway's poll loop, and a
// bounded line splitter for byte streams. Why not a library: Debian has none for NMEA over
// UDP/TCP, and the gateway needs only datagram and stream sockets, one accept, a non-blocking
// connect and a bounded queue per client; asio (libasio-dev) would add its executor model and
// a second event loop style to a single-threaded process of a few hundred lines.
//
// Every function that can fail returns -1 (or false) and fills `error` with a message naming
// the call, the address and errno's text; none throws.

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace alongside::gateway::net {

/// One resolved address.
struct Address {
  sockaddr_storage storage{};
  socklen_t length = 0;
  std::string text() const;  ///< "127.0.0.1:10110", "[::1]:10110"
};

/// getaddrinfo (numeric or name; blocking): the first address of `host` for a socket of `type`
/// (SOCK_DGRAM / SOCK_STREAM); passive for bind (host "0.0.0.0" / "::" for any).
bool resolve(const std::string& host, std::uint16_t port, int type, bool passive, Address& out,
             std::string& error);

/// A bound, non-blocking UDP socket (SO_REUSEADDR); its port in `bound_port`.
int bind_udp(const Address& at, std::uint16_t& bound_port, std::string& error);
/// A non-blocking UDP socket for sendto (SO_BROADCAST set, so x.x.x.255 works).
int udp_sender(const Address& to, std::string& error);
/// A listening, non-blocking TCP socket (SO_REUSEADDR, backlog 16); its port in `bound_port`.
int listen_tcp(const Address& at, std::uint16_t& bound_port, std::string& error);
/// Accepts one client (non-blocking fd) or returns -1 (EAGAIN: error empty).
int accept_client(int listen_fd, std::string& peer, std::string& error);
/// Starts a non-blocking connect; `in_progress` true while it completes (poll POLLOUT).
int connect_tcp(const Address& to, bool& in_progress, std::string& error);
/// After POLLOUT on a connecting socket: true if connected, else error set.
bool connect_finished(int fd, std::string& error);
/// Sends without SIGPIPE; returns bytes sent, 0 on EAGAIN, -1 on error (error set).
long send_some(int fd, std::string_view data, std::string& error);
/// close() unless fd < 0; sets fd to -1.
void close_fd(int& fd);

/// Splits a byte stream into lines (LF, with an optional CR before it). A line longer than
/// max_line bytes without LF is handed on as it is (the decoder counts it too long) and the rest
/// of it up to the next LF is dropped, so memory stays bounded whatever arrives.
class LineSplitter {
 public:
  explicit LineSplitter(std::size_t max_line) : max_line_(max_line) {}
  void feed(std::string_view bytes, const std::function<void(std::string_view)>& on_line);
  /// Hands on a final line without LF (a datagram's last line, a file's last line).
  void flush(const std::function<void(std::string_view)>& on_line);

 private:
  std::size_t max_line_;
  std::string buffer_;
  bool discarding_ = false;
};

}  // namespace alongside::gateway::net
