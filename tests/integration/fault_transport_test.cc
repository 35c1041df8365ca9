// The fault transport (common/dds/fault_transport.h) under real Fast DDS: two participants in
// one process on a claimed test domain (tests/common/test_domain.h), the writer's (or the
// reader's) participant with a fault profile the test writes. With a profile active the
// participants use the UDPv4 fault transport alone, intra-process delivery is off for the
// process and data-sharing is off on every endpoint, so every sample crosses the transport.
// Every wait has a deadline and a condition (the writer's fault counters say how many
// datagrams were let through); pacing the stream is the only sleep.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/fault_model.h"
#include "common/dds/fault_profile.h"
#include "common/dds/runtime.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/test_domain.h"

namespace alongside::dds {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using PositionWriter = Writer<PositionReport, PositionReportPubSubType>;
using PositionReader = Reader<PositionReport, PositionReportPubSubType>;

constexpr milliseconds kMatchDeadline = seconds(10);
constexpr milliseconds kDrainDeadline = seconds(10);
constexpr std::uint32_t kMmsi = 257'000'099;

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string test_name() { return ::testing::UnitTest::GetInstance()->current_test_info()->name(); }

/// "alongside_test/<pid>/<test>/<what>": no other test process uses it.
std::string topic_name(const std::string& what) {
  return "alongside_test/" + std::to_string(::getpid()) + "/" + test_name() + "/" + what;
}

/// Writes `text` to <tmp>/alongside-fault-test-<pid>/<test>_<name>.pbtxt; returns the path.
std::string write_profile(const std::string& name, const std::string& text) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("alongside-fault-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / (test_name() + "_" + name + ".pbtxt");
  std::ofstream(path) << text;
  return path.string();
}

ParticipantOptions options(const std::string& fault_profile = "") {
  ParticipantOptions o;
  o.domain_id = testing::test_domain();
  o.profiles_file = ALONGSIDE_PROFILES_FILE;
  o.fault_profile = fault_profile;
  return o;
}

PositionReport report(std::uint64_t seq) {
  PositionReport r;
  r.mmsi(kMmsi);
  r.ais_class(AIS_CLASS_A);
  r.sequence_number(seq);
  r.source_time_ns(unix_now_ns());
  r.longitude_deg(10.38);
  r.latitude_deg(63.45);
  return r;
}

/// What the reader got: sequence number, source and arrival time (Unix ns) of each sample.
struct Arrival {
  std::uint64_t seq;
  std::int64_t source_ns;
  std::int64_t arrival_ns;
};

class Recorder {
 public:
  void add(const PositionReport& r) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      arrivals_.push_back({r.sequence_number(), r.source_time_ns(), unix_now_ns()});
    }
    changed_.notify_all();
  }
  /// Waits until at least `count` samples arrived or `timeout` passed.
  bool wait_for(std::size_t count, milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return arrivals_.size() >= count; });
  }
  std::vector<Arrival> arrivals() {
    std::lock_guard<std::mutex> lock(mutex_);
    return arrivals_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Arrival> arrivals_;
};

/// A best-effort PositionReport link: writer on `writer_side`, reader on `reader_side`.
struct Link {
  Link(Participant& writer_side, Participant& reader_side)
      : writer(writer_side, topic_name("position_report"), "position_report_writer"),
        reader(reader_side, topic_name("position_report"), "position_report_reader",
               [this](const PositionReport& r) { recorder.add(r); }) {}

  bool matched() {
    return writer.wait_for_match(kMatchDeadline) && reader.wait_for_match(kMatchDeadline);
  }

  /// Writes sequence numbers 0..n-1, one every `period`.
  void stream(std::uint64_t n, std::chrono::microseconds period) {
    auto next = std::chrono::steady_clock::now();
    for (std::uint64_t seq = 0; seq < n; ++seq) {
      ASSERT_TRUE(writer.write(report(seq)));
      next += period;
      std::this_thread::sleep_until(next);
    }
  }

  Recorder recorder;
  PositionWriter writer;
  PositionReader reader;
};

/// Datagrams of user data the writer's transport let through (not dropped, not blacked out).
std::uint64_t passed(const FaultClassCounters& c) { return c.seen - c.dropped - c.blacked_out; }

/// Lengths of the runs of missing sequence numbers in 0..n-1.
std::vector<std::uint64_t> loss_runs(const std::vector<Arrival>& arrivals, std::uint64_t n) {
  std::vector<bool> got(n, false);
  for (const Arrival& a : arrivals) {
    if (a.seq < n) got[a.seq] = true;
  }
  std::vector<std::uint64_t> runs;
  std::uint64_t run = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    if (!got[i]) {
      ++run;
    } else if (run > 0) {
      runs.push_back(run);
      run = 0;
    }
  }
  if (run > 0) runs.push_back(run);
  return runs;
}

// ---- loss -------------------------------------------------------------------------------

TEST(FaultTransport, BernoulliLossWithinBinomialBound) {
  constexpr std::uint64_t kN = 3000;
  constexpr double kP = 0.3;
  Participant sender(options(write_profile("loss", R"(
seed: 42
rule { name: "loss30" loss { bernoulli { p: 0.3 } } }
)")));
  Participant receiver(options());
  ASSERT_TRUE(sender.fault_counters().has_value());
  ASSERT_FALSE(receiver.fault_counters().has_value());
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());
  link.stream(kN, std::chrono::microseconds(1000));
  const FaultCounters c = *sender.fault_counters();
  EXPECT_EQ(c.sent_user.seen, kN);
  ASSERT_TRUE(link.recorder.wait_for(passed(c.sent_user), kDrainDeadline));
  const double received = static_cast<double>(link.recorder.arrivals().size()) / kN;
  const double sigma = std::sqrt(kP * (1.0 - kP) / kN);
  std::printf("bernoulli p=0.3: received %.4f (expect %.4f +- %.4f), dropped %llu of %llu\n",
              received, 1.0 - kP, 4 * sigma, static_cast<unsigned long long>(c.sent_user.dropped),
              static_cast<unsigned long long>(c.sent_user.seen));
  EXPECT_NEAR(received, 1.0 - kP, 4.0 * sigma);
  EXPECT_EQ(c.sent_discovery.dropped, 0U);
  EXPECT_GT(c.sent_discovery.seen, 0U);
}

TEST(FaultTransport, GilbertElliottBurstsOfAboutTenMessages) {
  constexpr std::uint64_t kN = 3000;
  constexpr double kLoss = 0.3;
  Participant sender(options(write_profile("ge", R"(
seed: 7
rule {
  loss { gilbert_elliott { loss_rate: 0.3 mean_burst_messages: 10 } }
}
)")));
  Participant receiver(options());
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());
  link.stream(kN, std::chrono::microseconds(1000));
  const FaultCounters c = *sender.fault_counters();
  ASSERT_TRUE(link.recorder.wait_for(passed(c.sent_user), kDrainDeadline));
  const auto arrivals = link.recorder.arrivals();
  const double received = static_cast<double>(arrivals.size()) / kN;
  // The loss indicator is the chain's state (loss_in_bad 1, loss_in_good 0): variance of the
  // mean of a two-state chain, pi (1 - pi) / N * (1 + lambda) / (1 - lambda), with
  // lambda = 1 - p_gb - p_bg.
  const auto ge = *gilbert_elliott_from_burst_messages(kLoss, 10.0, 0.0, 1.0);
  const double lambda = 1.0 - ge.p_good_to_bad - ge.p_bad_to_good;
  const double sigma = std::sqrt(kLoss * (1.0 - kLoss) / kN * (1.0 + lambda) / (1.0 - lambda));
  const auto runs = loss_runs(arrivals, kN);
  double mean_run = 0.0;
  for (auto r : runs) mean_run += static_cast<double>(r);
  mean_run = runs.empty() ? 0.0 : mean_run / static_cast<double>(runs.size());
  std::printf(
      "gilbert-elliott loss 0.3 burst 10: received %.4f (expect %.4f +- %.4f), %zu loss "
      "runs, mean run %.2f messages\n",
      received, 1.0 - kLoss, 4 * sigma, runs.size(), mean_run);
  EXPECT_NEAR(received, 1.0 - kLoss, 4.0 * sigma);
  EXPECT_GT(mean_run, 3.0);
}

TEST(FaultTransport, ReceiveSideLossCountedOnTheReader) {
  constexpr std::uint64_t kN = 1000;
  constexpr double kP = 0.3;
  Participant sender(options());
  Participant receiver(options(write_profile("rx", R"(
seed: 3
rule { direction: RECEIVE loss { bernoulli { p: 0.3 } } }
)")));
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());
  link.stream(kN, std::chrono::microseconds(1000));
  // The receiver's counters say how many it let through; wait for those.
  ASSERT_TRUE(link.reader.wait_for(
      [&](const LinkStats&) {
        const auto c = *receiver.fault_counters();
        return c.received_user.seen >= kN &&
               link.recorder.arrivals().size() >= passed(c.received_user);
      },
      kDrainDeadline));
  const FaultCounters c = *receiver.fault_counters();
  const double received = static_cast<double>(link.recorder.arrivals().size()) / kN;
  std::printf("receive-side bernoulli p=0.3: received %.4f, reader dropped %llu of %llu\n",
              received, static_cast<unsigned long long>(c.received_user.dropped),
              static_cast<unsigned long long>(c.received_user.seen));
  EXPECT_NEAR(received, 1.0 - kP, 4.0 * std::sqrt(kP * (1.0 - kP) / kN));
  EXPECT_EQ(c.sent_user.dropped, 0U);
}

// ---- blackout ---------------------------------------------------------------------------

TEST(FaultTransport, BlackoutDropsEverythingInsideTheWindowOnly) {
  // Blackout [epoch + 0.5 s, epoch + 1.5 s) with the epoch 2 s from now, so the window opens
  // after the endpoints have matched.
  const std::int64_t epoch_ns = unix_now_ns() + 2'000'000'000LL;
  const std::int64_t window_start_ns = epoch_ns + 500'000'000LL;
  const std::int64_t window_end_ns = epoch_ns + 1'500'000'000LL;
  Participant sender(options(
      write_profile("blackout", "epoch_unix_ns: " + std::to_string(epoch_ns) +
                                    "\nrule { blackout { start_s: 0.5 duration_s: 1.0 } }\n")));
  Participant receiver(options());
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());
  ASSERT_LT(unix_now_ns(), window_start_ns - 200'000'000LL) << "matching took too long";
  // Stream until 1 s after the window closes.
  const auto n =
      static_cast<std::uint64_t>((window_end_ns + 1'000'000'000LL - unix_now_ns()) / 1'000'000LL);
  link.stream(n, std::chrono::microseconds(1000));
  const FaultCounters c = *sender.fault_counters();
  ASSERT_TRUE(link.recorder.wait_for(passed(c.sent_user), kDrainDeadline));
  const auto arrivals = link.recorder.arrivals();
  // Source time is stamped just before write(); the transport judges the send instant, a
  // little later. Margin for that: 20 ms.
  constexpr std::int64_t kMarginNs = 20'000'000LL;
  std::uint64_t inside = 0;
  for (const Arrival& a : arrivals) {
    if (a.source_ns >= window_start_ns && a.source_ns < window_end_ns - kMarginNs) ++inside;
  }
  // Which sequence numbers were sent clearly outside the window: all of them must arrive.
  std::vector<bool> got(n, false);
  for (const Arrival& a : arrivals) got[a.seq] = true;
  std::uint64_t received_before = 0, received_after = 0;
  for (const Arrival& a : arrivals) {
    if (a.source_ns < window_start_ns - kMarginNs) ++received_before;
    if (a.source_ns >= window_end_ns) ++received_after;
  }
  std::printf(
      "blackout 1 s: sent %llu, received %zu, blacked out %llu, inside window %llu, "
      "before %llu, after %llu\n",
      static_cast<unsigned long long>(n), arrivals.size(),
      static_cast<unsigned long long>(c.sent_user.blacked_out),
      static_cast<unsigned long long>(inside), static_cast<unsigned long long>(received_before),
      static_cast<unsigned long long>(received_after));
  EXPECT_EQ(inside, 0U);
  EXPECT_GT(c.sent_user.blacked_out, 900U);  // ~1000 at 1 kHz
  EXPECT_LT(c.sent_user.blacked_out, 1100U);
  EXPECT_EQ(c.sent_user.dropped, 0U);
  // Everything before and after arrived: all that was not blacked out.
  EXPECT_EQ(arrivals.size(), c.sent_user.seen - c.sent_user.blacked_out);
  EXPECT_GT(received_before, 0U);
  EXPECT_GT(received_after, 900U);
}

// ---- duplicates, reordering, delay --------------------------------------------------------

TEST(FaultTransport, DuplicatesReachDdsButEachSampleIsTakenOnce) {
  constexpr std::uint64_t kN = 1000;
  constexpr double kP = 0.5;
  Participant sender(options(write_profile("dup", "seed: 5\nrule { duplicate_p: 0.5 }\n")));
  Participant receiver(options());
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());
  link.stream(kN, std::chrono::microseconds(1000));
  ASSERT_TRUE(link.recorder.wait_for(kN, kDrainDeadline));
  const FaultCounters c = *sender.fault_counters();
  const auto arrivals = link.recorder.arrivals();
  std::vector<int> times(kN, 0);
  for (const Arrival& a : arrivals) ++times[a.seq];
  std::printf("duplicate_p 0.5: %llu of %llu datagrams sent twice, reader took %zu samples\n",
              static_cast<unsigned long long>(c.sent_user.duplicated),
              static_cast<unsigned long long>(c.sent_user.seen), arrivals.size());
  EXPECT_NEAR(static_cast<double>(c.sent_user.duplicated) / kN, kP,
              4.0 * std::sqrt(kP * (1 - kP) / kN));
  // DDS discards a sequence number it has already delivered: each sample exactly once.
  EXPECT_EQ(arrivals.size(), kN);
  EXPECT_TRUE(std::all_of(times.begin(), times.end(), [](int t) { return t == 1; }));
}

TEST(FaultTransport, ReorderedDatagramsAreOvertakenAndBestEffortDropsThem) {
  constexpr std::uint64_t kN = 1000;
  Participant sender(
      options(write_profile("reorder", "seed: 9\nrule { reorder_p: 0.1 reorder_window_ms: 5 }\n")));
  Participant receiver(options());
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());
  link.stream(kN, std::chrono::microseconds(1000));
  const FaultCounters c = *sender.fault_counters();
  // Every held datagram reaches the reader's transport; the reader's history decides. Wait
  // for the non-reordered ones, then for the reordered ones' window to pass (drained when
  // the delay queue is, bounded by the deadline).
  ASSERT_TRUE(link.recorder.wait_for(kN - c.sent_user.reordered, kDrainDeadline));
  const auto arrivals = link.recorder.arrivals();
  std::uint64_t out_of_order = 0;
  for (std::size_t i = 1; i < arrivals.size(); ++i) {
    if (arrivals[i].seq < arrivals[i - 1].seq) ++out_of_order;
  }
  std::printf(
      "reorder_p 0.1 window 5 ms: %llu datagrams held back, reader took %zu of %llu, "
      "%llu out of order\n",
      static_cast<unsigned long long>(c.sent_user.reordered), arrivals.size(),
      static_cast<unsigned long long>(kN), static_cast<unsigned long long>(out_of_order));
  EXPECT_NEAR(static_cast<double>(c.sent_user.reordered) / kN, 0.1, 4.0 * std::sqrt(0.09 / kN));
  EXPECT_EQ(c.sent_user.delayed, c.sent_user.reordered);
  // Fast DDS 2.9's best-effort reader drops a sample older than the newest it delivered, so
  // the overtaken datagrams are lost, not delivered out of order: the reorder is visible as
  // exactly that many missing sequence numbers, and what arrives is in order.
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_EQ(arrivals.size(), kN - c.sent_user.reordered);
}

TEST(FaultTransport, DelayWithJitterShowsInOneWayLatency) {
  // 50 ms +- 10 ms uniform; one sample per 25 ms so jitter cannot reorder the stream (a
  // best-effort reader would drop overtaken samples).
  constexpr std::uint64_t kN = 120;
  Participant sender(options(write_profile(
      "delay", "seed: 11\nrule { delay_ms: 50 jitter_ms: 10 jitter_distribution: UNIFORM }\n")));
  Participant receiver(options());
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());
  link.stream(kN, std::chrono::microseconds(25'000));
  ASSERT_TRUE(link.recorder.wait_for(kN, kDrainDeadline));
  std::vector<double> latency_ms;
  for (const Arrival& a : link.recorder.arrivals()) {
    latency_ms.push_back(static_cast<double>(a.arrival_ns - a.source_ns) / 1e6);
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  const double p50 = latency_ms[latency_ms.size() / 2];
  const double p95 = latency_ms[latency_ms.size() * 95 / 100];
  std::printf("delay 50 +- 10 ms: min %.2f p50 %.2f p95 %.2f max %.2f ms\n", latency_ms.front(),
              p50, p95, latency_ms.back());
  EXPECT_GE(latency_ms.front(), 40.0);
  EXPECT_NEAR(p50, 50.0, 5.0);
  EXPECT_LE(p95, 62.0);  // 60 ms + scheduling on a shared 2-core machine
  EXPECT_EQ(sender.fault_counters()->sent_user.delayed, kN);
}

// ---- discovery untouched, profile selection ------------------------------------------------

TEST(FaultTransport, FullUserDataLossLeavesDiscoveryAlone) {
  Participant sender(options(write_profile("blackhole", "rule { loss { bernoulli { p: 1 } } }\n")));
  Participant receiver(options());
  Link link(sender, receiver);
  ASSERT_TRUE(link.matched());  // SEDP went through
  // Liveliness (WLP, builtin) also goes through: the reader sees the writer alive.
  ASSERT_TRUE(link.reader.wait_for([](const LinkStats& s) { return s.alive_writers.load() >= 1; },
                                   kMatchDeadline));
  link.stream(100, std::chrono::microseconds(1000));
  const FaultCounters c = *sender.fault_counters();
  EXPECT_EQ(c.sent_user.seen, 100U);
  EXPECT_EQ(c.sent_user.dropped, 100U);
  EXPECT_GT(c.sent_discovery.seen, 0U);
  EXPECT_EQ(c.sent_discovery.dropped, 0U);
  EXPECT_TRUE(link.recorder.arrivals().empty());
  EXPECT_EQ(link.reader.stats().matched.load(), 1);
}

TEST(FaultTransport, TopicRuleHitsOnlyThatTopic) {
  const std::string lossy = topic_name("lossy");
  Participant sender(options(
      write_profile("topic", "rule { topic: \"" + lossy + "\" loss { bernoulli { p: 1 } } }\n")));
  Participant receiver(options());
  PositionWriter lossy_writer(sender, lossy, "position_report_writer");
  PositionReader lossy_reader(receiver, lossy, "position_report_reader", 16);
  Link link(sender, receiver);  // its own topic: untouched
  ASSERT_TRUE(link.matched());
  ASSERT_TRUE(lossy_writer.wait_for_match(kMatchDeadline));
  ASSERT_TRUE(lossy_reader.wait_for_match(kMatchDeadline));
  for (std::uint64_t seq = 0; seq < 20; ++seq) ASSERT_TRUE(lossy_writer.write(report(seq)));
  link.stream(20, std::chrono::microseconds(1000));
  ASSERT_TRUE(link.recorder.wait_for(20, kDrainDeadline));
  const FaultCounters c = *sender.fault_counters();
  EXPECT_EQ(c.sent_user.dropped, 20U);
  EXPECT_EQ(c.sent_user.seen, 40U);
  EXPECT_FALSE(lossy_reader.try_take().has_value());
}

TEST(FaultTransport, EnvironmentVariableSelectsTheProfile) {
  const std::string path = write_profile("env", "rule { loss { bernoulli { p: 1 } } }\n");
  ASSERT_EQ(::setenv(kFaultProfileEnv, path.c_str(), 1), 0);
  std::optional<Participant> sender;
  try {
    sender.emplace(options());
  } catch (...) {
    ::unsetenv(kFaultProfileEnv);
    throw;
  }
  ::unsetenv(kFaultProfileEnv);
  EXPECT_EQ(sender->fault_profile(), path);
  ASSERT_TRUE(sender->fault_counters().has_value());
  Participant receiver(options());
  EXPECT_FALSE(receiver.fault_counters().has_value());
  Link link(*sender, receiver);
  ASSERT_TRUE(link.matched());
  link.stream(10, std::chrono::microseconds(1000));
  EXPECT_EQ(sender->fault_counters()->sent_user.dropped, 10U);
  EXPECT_TRUE(link.recorder.arrivals().empty());
}

TEST(FaultTransport, BadProfilesAreRefusedNamingFileLineAndField) {
  struct Case {
    std::string name, text, line, field;
  };
  const std::vector<Case> cases = {
      {"unknown", "seed: 1\nrule {\n  los { bernoulli { p: 0.3 } }\n}\n", ":3", "los"},
      {"loss150", "seed: 1\nrule {\n  loss { bernoulli { p: 1.5 } }\n}\n", ":3",
       "rule[0].loss.bernoulli.p"},
      {"negative_delay", "rule {\n  delay_ms: -5\n}\n", ":2", "rule[0].delay_ms"},
  };
  for (const Case& c : cases) {
    const std::string path = write_profile(c.name, c.text);
    try {
      Participant p(options(path));
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const DdsError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path + c.line), std::string::npos) << what;
      EXPECT_NE(what.find(c.field), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace alongside::dds
