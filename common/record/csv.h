#pragma once
// record::write_csv (issue 8): every Protobuf channel of an MCAP log to one CSV file each, by
// reflection from the channel's Schema (a FileDescriptorSet, https://mcap.dev/spec/registry),
// so it works for any Protobuf channel, not only the Alongside topics.
//
// Format: RFC 4180 (CRLF line ends; a value with a comma, a double quote, CR or LF is quoted,
// its quotes doubled). One header row, then one row per message in file order.
// Columns: log_time_ns, publish_time_ns, sequence (MCAP Message fields), then every field of
// the message in declaration order:
// - nested messages flattened with dotted names ("timestamp.seconds"); an absent nested
//   message gives empty cells;
// - enums by value name (a number the schema does not name: the number);
// - repeated fields joined with ';' (repeated messages as compact text format);
// - double at 17 significant digits, float at 9 (round-trip), bool true/false, bytes as hex;
// - nesting deeper than 8 levels (recursive types) as one text-format cell.

#include <string>
#include <vector>

namespace alongside::record {

/// Writes <out_dir>/<topic>.csv for every Protobuf channel of the log at log_path (one file
/// or a rotated set, see record::log_files()). The file name is the channel topic with every
/// character outside [A-Za-z0-9._-] replaced by '_' and leading '_' dropped
/// ("alongside/position_report" -> "alongside_position_report.csv"); a second channel with
/// the same name gets "_<channel id>" appended. out_dir is created if missing. Returns the
/// files written, in channel order. Channels that are not Protobuf, or whose schema does not
/// build, are skipped with a note; messages that do not parse are skipped with a note (both
/// into *notes when given). Throws std::runtime_error naming the file when the log cannot be
/// read or a CSV cannot be written.
std::vector<std::string> write_csv(const std::string& log_path, const std::string& out_dir,
                                   std::vector<std::string>* notes = nullptr);

}  // namespace alongside::record
