#pragma once
// Helpers of the alongside-ais process tests: NMEA sentences built by hand (for values the
// encoder refuses to write), sockets, the gateway's logged ports, its --stats-out records.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "tests/common/wait_until.h"
#include "tests/integration/process.h"

namespace alongside::testing {

/// XOR of the characters, as two upper-case hex digits (NMEA 0183).
inline std::string nmea_checksum(std::string_view body) {
  unsigned x = 0;
  for (const char c : body) x ^= static_cast<unsigned char>(c);
  char out[3];
  std::snprintf(out, sizeof(out), "%02X", x & 0xFFU);
  return out;
}

/// "!<body>*hh".
inline std::string with_checksum(const std::string& body) {
  return "!" + body + "*" + nmea_checksum(body);
}

/// "\c:<unix s>*hh\" + sentence.
inline std::string tagged(std::int64_t unix_s, const std::string& sentence) {
  const std::string tag = "c:" + std::to_string(unix_s);
  return "\\" + tag + "*" + nmea_checksum(tag) + "\\" + sentence;
}

/// Six-bit payload writer: fields MSB first, armored (0-39 -> '0'.., 40-63 -> '`'..).
class Bits {
 public:
  Bits& put(std::int64_t value, int width) {
    for (int i = width - 1; i >= 0; --i) bits_.push_back(((value >> i) & 1) != 0);
    return *this;
  }
  /// The armored payload and its fill bits.
  std::pair<std::string, int> armor() const {
    std::string out;
    const int fill = static_cast<int>((6 - bits_.size() % 6) % 6);
    std::vector<bool> b = bits_;
    b.resize(b.size() + static_cast<std::size_t>(fill), false);
    for (std::size_t i = 0; i < b.size(); i += 6) {
      int v = 0;
      for (std::size_t k = 0; k < 6; ++k) v = (v << 1) | (b[i + k] ? 1 : 0);
      out.push_back(static_cast<char>(v < 40 ? v + 48 : v + 56));
    }
    return {out, fill};
  }

 private:
  std::vector<bool> bits_;
};

/// A type 1 sentence with raw field values as given (any value, in range or not).
inline std::string type1_raw(std::uint32_t mmsi, int heading, int lat_raw = 0x3412140,
                             int lon_raw = 0x6791AC0) {
  Bits b;
  b.put(1, 6).put(0, 2).put(mmsi, 30).put(0, 4).put(-128, 8).put(1023, 10).put(0, 1);
  b.put(lon_raw, 28).put(lat_raw, 27).put(3600, 12).put(heading, 9).put(60, 6).put(0, 2);
  b.put(0, 3).put(0, 1).put(0, 19);
  const auto [payload, fill] = b.armor();
  return with_checksum("AIVDM,1,1,,A," + payload + "," + std::to_string(fill));
}

/// The port the gateway logged for `url` ("url=<url> listening port=N"), within the deadline.
inline std::optional<int> logged_port(const Process& p, const std::string& url,
                                      std::chrono::milliseconds deadline) {
  const std::string key = "url=" + url + " listening port=";
  if (!p.wait_for_stderr(key, deadline)) return std::nullopt;
  const std::string err = p.stderr_text();
  const auto at = err.find(key) + key.size();
  return std::stoi(err.substr(at, err.find_first_not_of("0123456789", at) - at));
}

/// The last JSON record of a --stats-out file, if any.
inline std::optional<nlohmann::json> last_stats(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  if (last.empty()) return std::nullopt;
  try {
    return nlohmann::json::parse(last);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;  // a record being written
  }
}

inline sockaddr_in loopback(int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

/// A connected TCP socket to 127.0.0.1:port, or -1.
inline int tcp_connect(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const sockaddr_in a = loopback(port);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

inline bool send_all(int fd, const std::string& data) {
  std::size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::send(fd, data.data() + off, data.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace alongside::testing
