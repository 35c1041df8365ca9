// service::AuditLog (services/common/audit.h): one valid JSON object per line with the record's
// fields, nothing for the "" path, a start error naming the path when it cannot be opened, and
// whole lines from several threads at once.
#include "services/common/audit.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace alongside::service {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "service_audit_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

TEST(AuditLog, WritesOneJsonObjectPerLineWithTheRecordsFields) {
  const fs::path file = scratch("fields") / "sub" / "follower.audit.jsonl";  // parent created
  const std::int64_t before = unix_now_ns();
  {
    auto log = AuditLog::open(file.string(), "follower", "follower-id");
    EXPECT_EQ(log->path(), file.string());
    log->write(
        AuditRecord{.event = "rejected",
                    .topic = "alongside/position_report",
                    .mmsi = 257000001,
                    .sequence_number = 412,
                    .source_time_ns = 1797530033351522184,
                    .reason = "outlier",
                    .origin = "01.0f.8a.2c|0.0.1.2",
                    .detail = "jump \"50 m\"\nin 0.1 s \xff"});  // quotes, newline, bad UTF-8
    log->write(AuditRecord{.event = "command_sent"});            // the rest left out
    EXPECT_EQ(log->written(), 2U);
    EXPECT_EQ(log->write_failed(), 0U);
    // Flushed line by line: on disk before the log closes.
    EXPECT_EQ(lines_of(file).size(), 2U);
  }
  const std::int64_t after = unix_now_ns();
  const std::vector<std::string> lines = lines_of(file);
  ASSERT_EQ(lines.size(), 2U);
  const nlohmann::json a = nlohmann::json::parse(lines[0]);
  EXPECT_GE(a.at("time_unix_ns").get<std::int64_t>(), before);
  EXPECT_LE(a.at("time_unix_ns").get<std::int64_t>(), after);
  EXPECT_EQ(a.at("process"), "follower");
  EXPECT_EQ(a.at("identity"), "follower-id");
  EXPECT_EQ(a.at("event"), "rejected");
  EXPECT_EQ(a.at("topic"), "alongside/position_report");
  EXPECT_EQ(a.at("mmsi").get<std::uint32_t>(), 257000001U);
  EXPECT_EQ(a.at("sequence_number").get<std::uint64_t>(), 412U);
  EXPECT_EQ(a.at("source_time_ns").get<std::int64_t>(), 1797530033351522184);
  EXPECT_EQ(a.at("reason"), "outlier");
  EXPECT_EQ(a.at("origin"), "01.0f.8a.2c|0.0.1.2");
  const std::string detail = a.at("detail").get<std::string>();
  EXPECT_EQ(detail.rfind("jump \"50 m\"\nin 0.1 s ", 0), 0U) << detail;
  const nlohmann::json b = nlohmann::json::parse(lines[1]);
  EXPECT_EQ(b.at("event"), "command_sent");
  for (const char* absent :
       {"topic", "mmsi", "sequence_number", "source_time_ns", "reason", "origin", "detail"}) {
    EXPECT_FALSE(b.contains(absent)) << absent << " in " << lines[1];
  }

  // Appended, not truncated, when opened again.
  AuditLog::open(file.string(), "follower", "")->write(AuditRecord{.event = "third"});
  const std::vector<std::string> again = lines_of(file);
  ASSERT_EQ(again.size(), 3U);
  const nlohmann::json c = nlohmann::json::parse(again[2]);
  EXPECT_EQ(c.at("event"), "third");
  EXPECT_FALSE(c.contains("identity"));  // "" left out
}

TEST(AuditLog, AnEmptyPathWritesNothing) {
  const fs::path dir = scratch("none");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  {
    auto log = AuditLog::open("", "vessel", "vessel");
    log->write(AuditRecord{.event = "command_applied", .mmsi = 257000002});
    EXPECT_EQ(log->path(), "");
    EXPECT_EQ(log->write_failed(), 0U);
  }
  fs::current_path(cwd);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(AuditLog, DashWritesToStderr) {
  ::testing::internal::CaptureStderr();
  AuditLog::open("-", "vessel", "")
      ->write(AuditRecord{.event = "command_rejected", .reason = "old"});
  const std::string err = ::testing::internal::GetCapturedStderr();
  ASSERT_FALSE(err.empty());
  EXPECT_EQ(err.back(), '\n');
  const nlohmann::json j = nlohmann::json::parse(err);
  EXPECT_EQ(j.at("event"), "command_rejected");
  EXPECT_EQ(j.at("reason"), "old");
}

TEST(AuditLog, AnUnwritablePathThrowsNamingIt) {
  const fs::path dir = scratch("unwritable");
  // A regular file where the directory should be: fails for root too.
  std::ofstream(dir / "not_a_dir") << "x";
  const std::string path = (dir / "not_a_dir" / "audit.jsonl").string();
  try {
    AuditLog::open(path, "follower", "follower");
    FAIL() << "opened " << path;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  // A directory itself is no file either.
  EXPECT_THROW(AuditLog::open(dir.string(), "follower", ""), std::runtime_error);
}

TEST(AuditLog, SeveralThreadsWriteWholeLines) {
  const fs::path file = scratch("threads") / "audit.jsonl";
  constexpr int kThreads = 8;
  constexpr int kPerThread = 250;
  auto log = AuditLog::open(file.string(), "follower", "follower");
  {
    std::vector<std::jthread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&log, t] {
        for (int i = 1; i <= kPerThread; ++i) {
          log->write(AuditRecord{.event = "command_sent",
                                 .mmsi = static_cast<std::uint32_t>(100000000 + t),
                                 .sequence_number = static_cast<std::uint64_t>(i),
                                 .detail = std::string(static_cast<std::size_t>(50 + i), 'x')});
        }
      });
    }
  }
  EXPECT_EQ(log->written(), static_cast<std::uint64_t>(kThreads * kPerThread));
  EXPECT_EQ(log->write_failed(), 0U);
  const std::vector<std::string> lines = lines_of(file);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kThreads * kPerThread));
  std::set<std::pair<std::uint32_t, std::uint64_t>> seen;
  for (const std::string& line : lines) {
    const nlohmann::json j = nlohmann::json::parse(line);  // throws on an interleaved line
    const auto seq = j.at("sequence_number").get<std::uint64_t>();
    EXPECT_EQ(j.at("detail").get<std::string>().size(), 50U + seq);
    seen.emplace(j.at("mmsi").get<std::uint32_t>(), seq);
  }
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(kThreads * kPerThread));
}

}  // namespace
}  // namespace alongside::service
