#include "services/common/audit.h"

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <utility>

namespace alongside::service {

std::unique_ptr<AuditLog> AuditLog::open(const std::string& path, std::string process,
                                         std::string identity) {
  if (path.empty()) {
    return std::unique_ptr<AuditLog>(
        new AuditLog(path, nullptr, false, std::move(process), std::move(identity)));
  }
  if (path == "-") {
    return std::unique_ptr<AuditLog>(
        new AuditLog(path, stderr, false, std::move(process), std::move(identity)));
  }
  std::error_code ec;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  std::FILE* f = std::fopen(path.c_str(), "ae");
  if (f == nullptr) {
    throw std::runtime_error("audit log '" + path +
                             "': cannot open for appending: " + std::strerror(errno));
  }
  return std::unique_ptr<AuditLog>(
      new AuditLog(path, f, true, std::move(process), std::move(identity)));
}

AuditLog::AuditLog(std::string path, std::FILE* file, bool owned, std::string process,
                   std::string identity)
    : path_(std::move(path)),
      file_(file),
      owned_(owned),
      process_(std::move(process)),
      identity_(std::move(identity)) {}

AuditLog::~AuditLog() {
  if (owned_ && file_ != nullptr) std::fclose(file_);
}

void AuditLog::write(const AuditRecord& r) {
  if (file_ == nullptr) return;
  nlohmann::ordered_json j;
  j["time_unix_ns"] = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  j["process"] = process_;
  if (!identity_.empty()) j["identity"] = identity_;
  j["event"] = r.event;
  if (!r.topic.empty()) j["topic"] = r.topic;
  if (r.mmsi != 0) j["mmsi"] = r.mmsi;
  if (r.sequence_number != 0) j["sequence_number"] = r.sequence_number;
  if (r.source_time_ns != 0) j["source_time_ns"] = r.source_time_ns;
  if (!r.reason.empty()) j["reason"] = r.reason;
  if (!r.origin.empty()) j["origin"] = r.origin;
  if (!r.detail.empty()) j["detail"] = r.detail;
  if (!r.pair.empty()) j["pair"] = r.pair;
  const std::string line =
      j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    write_failed_.fetch_add(1);
    return;
  }
  written_.fetch_add(1);
}

std::string default_audit_path() {
  const char* dir = std::getenv("ALONGSIDE_LOG_DIR");
  const char* name = std::getenv("ALONGSIDE_PROCESS_NAME");
  if (dir == nullptr || *dir == '\0' || name == nullptr || *name == '\0') return {};
  return (std::filesystem::path(dir) / (std::string(name) + ".audit.jsonl")).string();
}

void add_audit_option(CLI::App& app, std::string& path) {
  path = default_audit_path();
  app.add_option("--audit-log", path,
                 "Audit log (JSON lines, docs/security.md): every rejected sample and every "
                 "command with its origin; '-' for stderr (default: "
                 "$ALONGSIDE_LOG_DIR/$ALONGSIDE_PROCESS_NAME.audit.jsonl under alongside-fleet, "
                 "else none)")
      ->capture_default_str();
}

}  // namespace alongside::service
