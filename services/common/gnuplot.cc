#include "services/common/gnuplot.h"

#include <spawn.h>
#include <sys/types.h>
#include <sys/wait.h>

#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

extern char** environ;

namespace alongside::service {

void run_gnuplot(const std::filesystem::path& script, const std::filesystem::path& working_dir) {
  std::vector<std::string> args = {"gnuplot", "-d", script.string()};
  const std::string command =
      "gnuplot -d " + script.string() +
      (working_dir.empty() ? std::string() : " (in " + working_dir.string() + ")");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!working_dir.empty()) posix_spawn_file_actions_addchdir_np(&actions, working_dir.c_str());
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw std::runtime_error("cannot run `" + command +
                             "`: " + std::generic_category().message(rc) +
                             (rc == ENOENT ? " (is gnuplot installed and on PATH?)" : ""));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      throw std::runtime_error("waiting for `" + command +
                               "` failed: " + std::generic_category().message(errno));
    }
  }
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    if (code == 0) return;
    throw std::runtime_error("`" + command + "` failed with exit status " + std::to_string(code) +
                             (code == 127 ? " (gnuplot not found?)" : ""));
  }
  if (WIFSIGNALED(status)) {
    throw std::runtime_error("`" + command + "` was killed by signal " +
                             std::to_string(WTERMSIG(status)));
  }
  throw std::runtime_error("`" + command + "` ended abnormally (wait status " +
                           std::to_string(status) + ")");
}

}  // namespace alongside::service
