#include "services/ais/net.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace alongside::gateway::net {
namespace {

std::string errno_text(const char* call, const std::string& what) {
  return std::string(call) + "(" + what + "): " + std::strerror(errno);
}

bool set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  return flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

std::uint16_t port_of(int fd) {
  sockaddr_storage s{};
  socklen_t len = sizeof(s);
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&s), &len) != 0) return 0;
  if (s.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&s)->sin_port);
  if (s.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&s)->sin6_port);
  return 0;
}

std::string text_of(const sockaddr_storage& s) {
  char host[INET6_ADDRSTRLEN] = {0};
  if (s.ss_family == AF_INET) {
    const auto* a = reinterpret_cast<const sockaddr_in*>(&s);
    ::inet_ntop(AF_INET, &a->sin_addr, host, sizeof(host));
    return std::string(host) + ":" + std::to_string(ntohs(a->sin_port));
  }
  if (s.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<const sockaddr_in6*>(&s);
    ::inet_ntop(AF_INET6, &a->sin6_addr, host, sizeof(host));
    return "[" + std::string(host) + "]:" + std::to_string(ntohs(a->sin6_port));
  }
  return "?";
}

}  // namespace

std::string Address::text() const { return text_of(storage); }

bool resolve(const std::string& host, std::uint16_t port, int type, bool passive, Address& out,
             std::string& error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = type;
  hints.ai_flags = passive ? AI_PASSIVE : 0;
  addrinfo* res = nullptr;
  const std::string service = std::to_string(port);
  const int rc = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &res);
  if (rc != 0 || res == nullptr) {
    error = "getaddrinfo(" + host + "): " + ::gai_strerror(rc);
    return false;
  }
  std::memcpy(&out.storage, res->ai_addr, res->ai_addrlen);
  out.length = static_cast<socklen_t>(res->ai_addrlen);
  ::freeaddrinfo(res);
  return true;
}

int bind_udp(const Address& at, std::uint16_t& bound_port, std::string& error) {
  int fd = ::socket(at.storage.ss_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error = errno_text("socket", at.text());
    return -1;
  }
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&at.storage), at.length) != 0 ||
      !set_nonblocking(fd)) {
    error = errno_text("bind", at.text());
    ::close(fd);
    return -1;
  }
  bound_port = port_of(fd);
  return fd;
}

int udp_sender(const Address& to, std::string& error) {
  int fd = ::socket(to.storage.ss_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || !set_nonblocking(fd)) {
    error = errno_text("socket", to.text());
    if (fd >= 0) ::close(fd);
    return -1;
  }
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_BROADCAST, &one, sizeof(one));
  return fd;
}

int listen_tcp(const Address& at, std::uint16_t& bound_port, std::string& error) {
  int fd = ::socket(at.storage.ss_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error = errno_text("socket", at.text());
    return -1;
  }
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&at.storage), at.length) != 0) {
    error = errno_text("bind", at.text());
    ::close(fd);
    return -1;
  }
  if (::listen(fd, 16) != 0 || !set_nonblocking(fd)) {
    error = errno_text("listen", at.text());
    ::close(fd);
    return -1;
  }
  bound_port = port_of(fd);
  return fd;
}

int accept_client(int listen_fd, std::string& peer, std::string& error) {
  sockaddr_storage s{};
  socklen_t len = sizeof(s);
  const int fd =
      ::accept4(listen_fd, reinterpret_cast<sockaddr*>(&s), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (fd < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      error = errno_text("accept", "listening socket");
    }
    return -1;
  }
  peer = text_of(s);
  return fd;
}

int connect_tcp(const Address& to, bool& in_progress, std::string& error) {
  in_progress = false;
  int fd = ::socket(to.storage.ss_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || !set_nonblocking(fd)) {
    error = errno_text("socket", to.text());
    if (fd >= 0) ::close(fd);
    return -1;
  }
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&to.storage), to.length) != 0) {
    if (errno == EINPROGRESS) {
      in_progress = true;
      return fd;
    }
    error = errno_text("connect", to.text());
    ::close(fd);
    return -1;
  }
  return fd;
}

bool connect_finished(int fd, std::string& error) {
  int err = 0;
  socklen_t len = sizeof(err);
  if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) != 0) err = errno;
  if (err != 0) {
    error = std::string("connect: ") + std::strerror(err);
    return false;
  }
  return true;
}

long send_some(int fd, std::string_view data, std::string& error) {
  const ssize_t n = ::send(fd, data.data(), data.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    error = errno_text("send", "socket");
    return -1;
  }
  return static_cast<long>(n);
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

void LineSplitter::feed(std::string_view bytes,
                        const std::function<void(std::string_view)>& on_line) {
  while (!bytes.empty()) {
    const auto lf = bytes.find('\n');
    const std::string_view part = bytes.substr(0, lf);
    if (discarding_) {
      // The rest of an over-long line: dropped up to its LF.
    } else if (buffer_.size() + part.size() > max_line_) {
      buffer_.append(part.substr(0, max_line_ + 1 - std::min(buffer_.size(), max_line_ + 1)));
      on_line(buffer_);  // over max_line: the decoder counts it too long
      buffer_.clear();
      discarding_ = true;
    } else {
      buffer_.append(part);
    }
    if (lf == std::string_view::npos) return;
    if (!discarding_) {
      std::string_view line(buffer_);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      on_line(line);
    }
    buffer_.clear();
    discarding_ = false;
    bytes.remove_prefix(lf + 1);
  }
}

void LineSplitter::flush(const std::function<void(std::string_view)>& on_line) {
  if (!discarding_ && !buffer_.empty()) {
    std::string_view line(buffer_);
    if (line.back() == '\r') line.remove_suffix(1);
    on_line(line);
  }
  buffer_.clear();
  discarding_ = false;
}

}  // namespace alongside::gateway::net
