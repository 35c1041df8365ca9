#pragma once
// A DDS domain id that no other test process on this machine holds while this one runs.
//
// ctest -j runs every test case as its own process, several at once; two on the same domain
// would hear each other's samples (the same topics, the same MMSIs). A pid-derived id collides
// by chance, so each process instead claims one: it takes an exclusive, non-blocking flock on
// <tmp>/alongside-test-domains/<id>.lock, trying ids from a pid-derived start upwards through
// kFirst..kLast. The kernel drops the lock when the process exits, however it exits, so no id
// leaks. Domain 0 (the demo's) and a few below kFirst are never used by tests.

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace alongside::testing {

/// The claimed domain id, in [kFirst, kLast]; the same on every call in this process.
/// @throws std::runtime_error when every id is held (more than 220 DDS tests at once).
inline int test_domain() {
  constexpr int kFirst = 10;
  constexpr int kLast = 229;  // Fast DDS's default port mapping allows 0..232
  static const int claimed = [] {
    const char* tmp = std::getenv("TMPDIR");
    const std::filesystem::path dir =
        std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / "alongside-test-domains";
    std::filesystem::create_directories(dir);
    const int span = kLast - kFirst + 1;
    const int start = static_cast<int>(::getpid() % span);
    for (int i = 0; i < span; ++i) {
      const int domain = kFirst + (start + i) % span;
      const std::string path = (dir / (std::to_string(domain) + ".lock")).string();
      const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd < 0) continue;
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return domain;  // fd stays open: lock held
      ::close(fd);
    }
    throw std::runtime_error("no free test DDS domain in " + dir.string());
  }();
  return claimed;
}

}  // namespace alongside::testing
