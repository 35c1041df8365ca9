// alongside-report end to end: the synthetic voyage written as an MCAP log (mcap::Writer, the
// topic codecs, the "alongside.fleet" metadata, as alongside-record writes it) and read back by
// the tool through record::read_voyage; outputs, CSV, and the bad inputs' exit codes.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/dds/adapter.h"
#include "common/mcap/mcap.h"
#include "common/record/topic_codec.h"
#include "tests/unit/report/synthetic_voyage.h"

extern char** environ;

namespace alongside::report {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("alongside_report_cli_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T>
void write_topic(mcap::Writer& w, record::Topic topic, const std::vector<record::Stamped<T>>& v) {
  const record::TopicInfo& info = record::topic_info(topic);
  const std::uint16_t schema =
      w.add_schema(info.proto_name, "protobuf", record::descriptor_set(topic));
  const std::uint16_t channel = w.add_channel(
      schema, info.dds_topic, "protobuf",
      {{std::string(record::kSchemaVersionKey), std::to_string(record::kSchemaVersion)}});
  std::uint32_t seq = 0;
  for (const auto& s : v) {
    const std::string bytes = record::to_proto(dds::to_dds(s.sample)).SerializeAsString();
    w.write(channel, ++seq, static_cast<std::uint64_t>(s.log_time_ns),
            static_cast<std::uint64_t>(s.publish_time_ns), bytes);
  }
}

std::string write_log(const fs::path& dir) {
  const record::Voyage v = test::synthetic_voyage();
  const std::string path = (dir / "voyage.mcap").string();
  mcap::WriterOptions o;
  o.profile = "alongside";
  mcap::Writer w(path, o);
  w.add_metadata("alongside.fleet", v.fleet);
  write_topic(w, record::Topic::kPositionReport, v.position_reports);
  write_topic(w, record::Topic::kOwnShipState, v.own_ship_states);
  write_topic(w, record::Topic::kThrustCommand, v.thrust_commands);
  write_topic(w, record::Topic::kStationSetpoint, v.station_setpoints);
  write_topic(w, record::Topic::kCoordinationStatus, v.coordination_statuses);
  w.close();
  return path;
}

// Runs alongside-report with `args`; stdout and stderr into files of `dir`. @return exit code.
int run_report(const fs::path& dir, const std::vector<std::string>& args) {
  std::vector<std::string> all = {ALONGSIDE_REPORT_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string out = (dir / "stdout.txt").string(), err = (dir / "stderr.txt").string();
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, all[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ReportCli, WritesEveryOutputOfARecordedLog) {
  const fs::path dir = fresh_dir("full");
  const std::string log = write_log(dir);
  const fs::path out = dir / "report";
  ASSERT_EQ(run_report(dir, {log, "--out", out.string(), "--csv", (dir / "csv").string(),
                             "--format", "png"}),
            0)
      << slurp(dir / "stderr.txt");
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("## Run 1: vessel 257000002, follower 1"), std::string::npos);
  EXPECT_NE(md.find("| approach 1 | 0.000 | 5.000 | 5.000 | 5.000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("](plots/xy.png)"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "report.json"));
  ASSERT_EQ(j.at("runs").size(), 2u);
  EXPECT_NEAR(j.at("runs").at(0).at("settling_time_s").get<double>(), 5.0, 1e-9);
  EXPECT_EQ(j.at("runs").at(0).at("whole").at("link").at("lost"), 11);
  EXPECT_EQ(j.at("t0_source"), "fleet epoch_unix_ns");
  EXPECT_GT(fs::file_size(out / "plots" / "run1_errors.png"), 0u);
  EXPECT_FALSE(fs::exists(out / "plots" / "run1_errors.svg"));  // --format png
  std::size_t csvs = 0;
  for (const auto& e : fs::directory_iterator(dir / "csv")) csvs += e.path().extension() == ".csv";
  EXPECT_EQ(csvs, 5u);  // one per channel written
}

TEST(ReportCli, MarkdownOnStdoutByDefaultAndVesselFilter) {
  const fs::path dir = fresh_dir("stdout");
  const std::string log = write_log(dir);
  ASSERT_EQ(run_report(dir, {log, "--vessel-mmsi", "123"}), 0) << slurp(dir / "stderr.txt");
  EXPECT_NE(
      slurp(dir / "stdout.txt").find("**No follower run:** no CoordinationStatus of vessel 123"),
      std::string::npos);
}

TEST(ReportCli, BadInputsExitOneNamingTheCause) {
  const fs::path dir = fresh_dir("bad");
  const fs::path text = dir / "notes.txt";
  std::ofstream(text) << "not an MCAP file\n";
  EXPECT_EQ(run_report(dir, {text.string()}), 1);
  EXPECT_NE(slurp(dir / "stderr.txt").find(text.string()), std::string::npos)
      << slurp(dir / "stderr.txt");
  EXPECT_EQ(run_report(dir, {(dir / "missing.mcap").string()}), 1);
  const std::string log = write_log(dir);
  EXPECT_EQ(run_report(dir, {log, "--settle-band-m", "0"}), 1);
  EXPECT_EQ(run_report(dir, {log, "--markdown", "-", "--json", "-"}), 1);
  EXPECT_EQ(run_report(dir, {log, "--format", "gif"}), 1);
}

TEST(ReportCli, PlotFailureIsExitThreeAndTheReportIsStillWritten) {
  const fs::path dir = fresh_dir("plotfail");
  const std::string log = write_log(dir);
  const fs::path md = dir / "r.md";
  EXPECT_EQ(run_report(dir, {log, "--markdown", md.string(), "--plots", "/proc/nope"}), 3);
  EXPECT_NE(slurp(md).find("## Run 1"), std::string::npos);
  EXPECT_NE(slurp(dir / "stderr.txt").find("/proc/nope"), std::string::npos);
}

}  // namespace
}  // namespace alongside::report
