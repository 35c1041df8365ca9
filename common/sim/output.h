#pragma once
// Run outputs: the time-series CSV (one row per control step) and the summary JSON whose
// shape other tools and checks read:
//   {"scenario", "scheme", "feedback", "duration_s", "finite", "settling_time_s" (number or
//    null), "steady_state": {"from_s", "max_position_error_m", "rms_position_error_m",
//    "max_heading_error_rad", "max_velocity_error_m_s"}, "max_abs_tau_b": [X, Y, N],
//    "saturated_fraction"}

#include <ostream>
#include <string>
#include <vector>

#include "common/sim/simulation.h"

namespace alongside::sim {

/// Column names of the CSV, with units, in order.
const std::vector<std::string>& csv_columns();

/// Streams samples as CSV rows (header first).
class CsvWriter {
 public:
  explicit CsvWriter(std::ostream& out);
  void write(const Sample& s);

 private:
  std::ostream& out_;
};

/// The summary as JSON text (pretty-printed, 2-space indent).
std::string summary_json(const Summary& s);

}  // namespace alongside::sim
