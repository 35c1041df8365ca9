#pragma once
// The audit log of a fleet process (issue 9, docs/security.md): one JSON object per line for
// every rejected sample and every command with its origin, appended and flushed line by line
// so that a crash loses at most the line being written.
//
//   {"time_unix_ns":1797530033451522184,"process":"follower","identity":"follower",
//    "event":"rejected","topic":"alongside/position_report","mmsi":257000001,
//    "sequence_number":412,"source_time_ns":1797530033351522184,"reason":"outlier",
//    "origin":"01.0f.8a.2c.11.73.5e.02.01.00.00.00|0.0.1.2","detail":"jump 50.0 m in 0.1 s"}
//
// time_unix_ns is the writer's wall clock (system_clock) when the line was written; origin is
// the DDS writer's GUID (dds::SampleOrigin::writer_guid; for an operator action, the console
// client). Fields that do not apply are left out (mmsi 0, empty strings).
//
//   auto audit = service::AuditLog::open(path, "follower", fleet.identity);
//   audit->write({.event = "command_sent", .topic = topics::kThrustCommand, ...});

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace alongside::service {

/// One audit line. Every member has a default member initializer, so that designated
/// initializers may leave any out (-Wmissing-field-initializers).
struct AuditRecord {
  std::string event{};  ///< rejected, command_sent, command_applied, setpoint_applied, ...
  std::string topic{};  ///< the DDS topic
  std::uint32_t mmsi = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;  ///< the sample's own source time, ns since the Unix epoch
  std::string reason{};             ///< why it was rejected (the gate's reason name)
  std::string origin{};             ///< who sent it: writer GUID, or console client
  std::string detail{};             ///< free text: values, limits
  /// A multi-pair follower's pair (alongside-follower --pairs, issue 10); empty: not one.
  std::string pair{};
};

/// An append-only JSON-lines file (or stderr). Thread-safe.
class AuditLog {
 public:
  /// path "": no audit log (write() drops; enabled() is false); "-": stderr. Creates the parent
  /// directory. Throws std::runtime_error naming the path when it cannot be opened.
  static std::unique_ptr<AuditLog> open(const std::string& path, std::string process,
                                        std::string identity);
  ~AuditLog();
  AuditLog(const AuditLog&) = delete;
  AuditLog& operator=(const AuditLog&) = delete;

  /// Appends one line and flushes it. A failed write is counted (write_failed()), not thrown.
  void write(const AuditRecord& record);
  const std::string& path() const { return path_; }
  /// False for the "" path: callers on a hot path skip building records.
  bool enabled() const { return file_ != nullptr; }
  std::uint64_t written() const { return written_.load(); }
  std::uint64_t write_failed() const { return write_failed_.load(); }

 private:
  AuditLog(std::string path, std::FILE* file, bool owned, std::string process,
           std::string identity);

  const std::string path_;
  std::FILE* const file_;
  const bool owned_;
  const std::string process_;
  const std::string identity_;
  std::mutex mutex_;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> write_failed_{0};
};

/// The default audit log path: $ALONGSIDE_LOG_DIR/$ALONGSIDE_PROCESS_NAME.audit.jsonl under
/// alongside-fleet (both set), else "" (none).
std::string default_audit_path();

/// Registers --audit-log PATH on `app`, bound to `path` (initialised to default_audit_path()).
void add_audit_option(CLI::App& app, std::string& path);

}  // namespace alongside::service
