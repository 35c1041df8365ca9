#pragma once
// Running gnuplot (Debian's gnuplot-nox) on a script: alongside-sim's thesis figures
// (services/sim/plot.cc) and alongside-report's run figures (services/report/report_render.cc).

#include <filesystem>

namespace alongside::service {

/// Runs `gnuplot -d <script>` (-d: default settings, no ~/.gnuplot) and waits for it; stdout
/// and stderr are inherited. With a working_dir gnuplot runs there (a script naming its files
/// relative to its own directory), else in this process's.
/// @throws std::runtime_error naming the command: gnuplot missing (a hint to install it), a
///         non-zero exit status, a signal.
void run_gnuplot(const std::filesystem::path& script,
                 const std::filesystem::path& working_dir = {});

}  // namespace alongside::service
