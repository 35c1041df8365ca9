// alongside::dds_runtime over real Fast DDS: two participants in one process on a test-unique
// domain (from the PID) with test-unique topic names, so tests run in parallel (ctest -j) never
// see each other's samples. Every wait has a deadline; nothing sleeps and hopes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>
#include <thread>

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
using ThrustWriter = Writer<ThrustCommand, ThrustCommandPubSubType>;
using ThrustReader = Reader<ThrustCommand, ThrustCommandPubSubType>;

constexpr milliseconds kMatchDeadline = seconds(10);
constexpr milliseconds kSampleDeadline = seconds(5);

/// A DDS domain no other test process holds while this one runs (tests/common/test_domain.h).
int test_domain() { return testing::test_domain(); }

ParticipantOptions options(const std::string& profile = "alongside_participant") {
  ParticipantOptions o;
  o.domain_id = test_domain();
  o.profile = profile;
  o.profiles_file = ALONGSIDE_PROFILES_FILE;
  return o;
}

/// "alongside_test/<pid>/<test>/<what>": no other test process uses it.
std::string topic_name(const std::string& what) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return "alongside_test/" + std::to_string(::getpid()) + "/" + info->name() + "/" + what;
}

PositionReport report(std::uint32_t mmsi, std::uint64_t seq) {
  PositionReport r;
  r.mmsi(mmsi);
  r.ais_class(AIS_CLASS_A);
  r.sequence_number(seq);
  r.source_time_ns(1'700'000'000'000'000'000LL + static_cast<std::int64_t>(seq) * 100'000'000LL);
  r.navigation_status(0);
  r.rate_of_turn_deg_per_min(-12.5);
  r.sog_kn(10.25 + static_cast<double>(seq) * 0.001);
  r.position_accuracy_high(true);
  r.longitude_deg(10.3951234567);
  r.latitude_deg(63.4305123456 + static_cast<double>(seq) * 1e-7);
  r.cog_deg(45.125);
  r.true_heading_deg(44.0);
  r.utc_second(static_cast<std::uint8_t>(seq % 60));
  r.manoeuvre_indicator(1);
  r.raim(true);
  return r;
}

TEST(DdsRuntime, PositionReportsArriveIntact) {
  Participant leader(options());
  Participant follower(options());
  EXPECT_EQ(leader.domain_id(), test_domain());
  EXPECT_EQ(leader.profiles_file(), ALONGSIDE_PROFILES_FILE);
  const std::string topic = topic_name("position_report");
  PositionWriter writer(leader, topic, "position_report_writer");
  PositionReader reader(follower, topic, "position_report_reader", 128);
  ASSERT_TRUE(writer.wait_for_match(kMatchDeadline));
  ASSERT_TRUE(reader.wait_for_match(kMatchDeadline));

  constexpr std::uint64_t kCount = 50;
  constexpr std::uint32_t kMmsi = 257123450;
  for (std::uint64_t seq = 0; seq < kCount; ++seq) {
    ASSERT_TRUE(writer.write(report(kMmsi, seq)));
    std::this_thread::sleep_for(milliseconds(2));  // a paced stream, well inside the deadline
  }
  for (std::uint64_t seq = 0; seq < kCount; ++seq) {
    const auto got = reader.take(kSampleDeadline);
    ASSERT_TRUE(got.has_value()) << "sample " << seq << " did not arrive";
    const PositionReport want = report(kMmsi, seq);
    EXPECT_EQ(*got, want) << "sample " << seq;
    EXPECT_EQ(got->mmsi(), kMmsi);
    EXPECT_EQ(got->sequence_number(), seq);
    EXPECT_EQ(got->latitude_deg(), want.latitude_deg());
  }
  EXPECT_EQ(reader.stats().samples_received.load(), kCount);
  EXPECT_EQ(reader.stats().queue_dropped.load(), 0U);
  EXPECT_EQ(reader.stats().incompatible_qos.load(), 0U);
  EXPECT_EQ(reader.stats().listener_errors.load(), 0U);
  EXPECT_FALSE(reader.try_take().has_value());
}

TEST(DdsRuntime, ThrustCommandReliableRoundTrip) {
  Participant follower(options());
  Participant vessel(options());
  const std::string command_topic = topic_name("thrust_command");
  const std::string echo_topic = topic_name("thrust_command_echo");

  // The vessel echoes every command back from its reader callback.
  ThrustWriter echo_writer(vessel, echo_topic, "thrust_command_writer");
  std::atomic<int> echo_failures{0};
  ThrustReader vessel_reader(vessel, command_topic, "thrust_command_reader",
                             [&](const ThrustCommand& cmd) {
                               if (!echo_writer.write(cmd)) echo_failures.fetch_add(1);
                             });
  ThrustWriter command_writer(follower, command_topic, "thrust_command_writer");
  ThrustReader echo_reader(follower, echo_topic, "thrust_command_reader");
  ASSERT_TRUE(command_writer.wait_for_match(kMatchDeadline));
  ASSERT_TRUE(echo_writer.wait_for_match(kMatchDeadline));
  ASSERT_TRUE(echo_reader.wait_for_match(kMatchDeadline));

  for (std::uint64_t seq = 0; seq < 5; ++seq) {
    ThrustCommand cmd;
    cmd.vessel_mmsi(257999000);
    cmd.follower_id(3);
    cmd.sequence_number(seq);
    cmd.source_time_ns(1'700'000'000'123'456'789LL + static_cast<std::int64_t>(seq));
    cmd.valid_for_ns(200'000'000);
    cmd.force_x_n(1.5e4 + static_cast<double>(seq));
    cmd.force_y_n(-2.25e3);
    cmd.moment_z_nm(3.125e5);
    ASSERT_TRUE(command_writer.write(cmd));
    const auto back = echo_reader.take(kSampleDeadline);
    ASSERT_TRUE(back.has_value()) << "command " << seq << " did not come back";
    EXPECT_EQ(*back, cmd);
  }
  EXPECT_EQ(echo_failures.load(), 0);
  EXPECT_EQ(vessel_reader.stats().samples_received.load(), 5U);
  EXPECT_EQ(vessel_reader.stats().listener_errors.load(), 0U);
}

TEST(DdsRuntime, DeadlineMissCountedWhenWriterStops) {
  Participant leader(options());
  Participant follower(options());
  const std::string topic = topic_name("position_report");
  PositionWriter writer(leader, topic, "position_report_writer");
  PositionReader reader(follower, topic, "position_report_reader");
  ASSERT_TRUE(writer.wait_for_match(kMatchDeadline));
  ASSERT_TRUE(reader.wait_for_match(kMatchDeadline));

  ASSERT_TRUE(writer.write(report(257000001, 0)));
  ASSERT_TRUE(reader.take(kSampleDeadline).has_value());
  const std::uint64_t missed_before = reader.stats().deadline_missed.load();
  // The writer stops; the 200 ms deadline of the profile passes.
  EXPECT_TRUE(reader.wait_for(
      [&](const LinkStats& s) { return s.deadline_missed.load() > missed_before; }, seconds(5)));
  EXPECT_TRUE(
      writer.wait_for([](const LinkStats& s) { return s.deadline_missed.load() > 0; }, seconds(5)));
  EXPECT_EQ(reader.stats().incompatible_qos.load(), 0U);
}

TEST(DdsRuntime, UdpOnlyParticipantsMatch) {
  Participant a(options("alongside_participant_udp"));
  Participant b(options("alongside_participant_udp"));
  const std::string topic = topic_name("thrust_command");
  ThrustWriter writer(a, topic, "thrust_command_writer");
  ThrustReader reader(b, topic, "thrust_command_reader");
  ASSERT_TRUE(writer.wait_for_match(kMatchDeadline));
  ThrustCommand cmd;
  cmd.vessel_mmsi(1);
  cmd.force_x_n(42.0);
  ASSERT_TRUE(writer.write(cmd));
  const auto got = reader.take(kSampleDeadline);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(*got, cmd);
}

TEST(DdsRuntime, MismatchedDeadlineProfilesDoNotMatch) {
  // fastdds-notes.md: a 200 ms writer does not serve a reader asking for 100 ms.
  Participant a(options());
  Participant b(options());
  const std::string topic = topic_name("position_report");
  PositionWriter writer(a, topic, "position_report_writer");
  Reader<PositionReport, PositionReportPubSubType> reader(b, topic, "thrust_command_reader");
  EXPECT_TRUE(reader.wait_for([](const LinkStats& s) { return s.incompatible_qos.load() > 0; },
                              kMatchDeadline));
  EXPECT_EQ(reader.stats().matched.load(), 0);
}

/// The QoS each profile of deploy/qos/alongside_profiles.xml promises (its header comment).
struct ExpectedQos {
  std::string role;
  bool reliable;
  bool transient_local;
  std::int32_t depth;
  std::int64_t deadline_ms;  // 0: none (infinite)
  bool liveliness_1s;
};

TEST(DdsRuntime, ProfilesHaveTheDocumentedQos) {
  namespace fdds = eprosima::fastdds::dds;
  using eprosima::fastrtps::types::ReturnCode_t;
  Participant keep_profiles_loaded(options());  // loads the file (load_profiles() first)
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipant* raw = factory->create_participant(
      static_cast<fdds::DomainId_t>(test_domain()), fdds::PARTICIPANT_QOS_DEFAULT);
  ASSERT_NE(raw, nullptr);
  fdds::Publisher* pub = raw->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::Subscriber* sub = raw->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  ASSERT_NE(pub, nullptr);
  ASSERT_NE(sub, nullptr);
  const ExpectedQos expected[] = {
      {"position_report", false, false, 1, 200, true},
      {"own_ship_state", false, false, 1, 200, true},
      {"thrust_command", true, false, 1, 100, true},
      {"coordination_status", true, false, 10, 0, false},
      {"static_voyage_data", true, true, 1, 0, false},
      {"station_setpoint", true, true, 1, 0, false},
  };
  for (const ExpectedQos& e : expected) {
    SCOPED_TRACE(e.role);
    fdds::DataWriterQos wq;
    fdds::DataReaderQos rq;
    ASSERT_EQ(pub->get_datawriter_qos_from_profile(e.role + "_writer", wq),
              ReturnCode_t::RETCODE_OK);
    ASSERT_EQ(sub->get_datareader_qos_from_profile(e.role + "_reader", rq),
              ReturnCode_t::RETCODE_OK);
    const auto reliability =
        e.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    const auto durability =
        e.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    EXPECT_EQ(wq.reliability().kind, reliability);
    EXPECT_EQ(rq.reliability().kind, reliability);
    EXPECT_EQ(wq.durability().kind, durability);
    EXPECT_EQ(rq.durability().kind, durability);
    EXPECT_EQ(wq.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(rq.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(wq.history().depth, e.depth);
    EXPECT_EQ(rq.history().depth, e.depth);
    if (e.deadline_ms > 0) {
      EXPECT_EQ(wq.deadline().period.to_ns(), e.deadline_ms * 1'000'000);
      EXPECT_EQ(rq.deadline().period.to_ns(), e.deadline_ms * 1'000'000);
    } else {
      EXPECT_EQ(wq.deadline().period, eprosima::fastrtps::c_TimeInfinite);
      EXPECT_EQ(rq.deadline().period, eprosima::fastrtps::c_TimeInfinite);
    }
    if (e.liveliness_1s) {
      EXPECT_EQ(wq.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
      EXPECT_EQ(rq.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
      EXPECT_EQ(wq.liveliness().lease_duration.to_ns(), 1'000'000'000);
      EXPECT_EQ(rq.liveliness().lease_duration.to_ns(), 1'000'000'000);
    }
  }
  EXPECT_EQ(raw->delete_contained_entities(), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(factory->delete_participant(raw), ReturnCode_t::RETCODE_OK);
}

TEST(DdsRuntime, UnknownParticipantProfileIsNamed) {
  try {
    Participant p(options("no_such_participant_profile"));
    FAIL() << "created a participant from a missing profile";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_participant_profile"), std::string::npos)
        << e.what();
  }
}

TEST(DdsRuntime, UnknownEndpointProfileIsNamed) {
  Participant p(options());
  try {
    PositionWriter w(p, topic_name("position_report"), "no_such_writer_profile");
    FAIL() << "created a writer from a missing profile";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_writer_profile"), std::string::npos) << e.what();
  }
  try {
    PositionReader r(p, topic_name("position_report"), "no_such_reader_profile");
    FAIL() << "created a reader from a missing profile";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_reader_profile"), std::string::npos) << e.what();
  }
}

TEST(DdsRuntime, TopicWithAnotherTypeIsRefused) {
  Participant p(options());
  const std::string topic = topic_name("shared");
  PositionWriter w(p, topic, "position_report_writer");
  EXPECT_THROW(ThrustWriter(p, topic, "thrust_command_writer"), DdsError);
}

TEST(DdsRuntime, BadProfilesFileAndDomainAreNamed) {
  ParticipantOptions o = options();
  o.profiles_file = "/nonexistent/alongside_profiles.xml";
  try {
    Participant p(o);
    FAIL() << "loaded a missing profiles file";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/alongside_profiles.xml"), std::string::npos)
        << e.what();
  }
  o = options();
  o.domain_id = 233;
  try {
    Participant p(o);
    FAIL() << "accepted domain 233";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("233"), std::string::npos) << e.what();
  }
}

TEST(DdsRuntime, ProfilesFileResolutionOrder) {
  ParticipantOptions o;
  o.fallback_profiles_file = "fallback.xml";
  ::unsetenv("FASTDDS_DEFAULT_PROFILES_FILE");
  EXPECT_EQ(resolve_profiles_file(o), "fallback.xml");
  ::setenv("FASTDDS_DEFAULT_PROFILES_FILE", "env.xml", 1);
  EXPECT_EQ(resolve_profiles_file(o), "env.xml");
  o.profiles_file = "flag.xml";
  EXPECT_EQ(resolve_profiles_file(o), "flag.xml");
  ::unsetenv("FASTDDS_DEFAULT_PROFILES_FILE");
  EXPECT_THROW(resolve_profiles_file(ParticipantOptions{}), DdsError);
}

}  // namespace
}  // namespace alongside::dds
