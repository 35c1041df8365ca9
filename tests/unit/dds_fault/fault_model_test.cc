// The loss models and the decision engine (common/dds/fault_model.h) and the RTPS datagram
// classifier (common/dds/fault_transport.h), on synthetic message sequences.
#include "common/dds/fault_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "common/dds/fault_transport.h"

namespace alongside::dds {
namespace {

FaultMessage user_message(double t_s = 0.0) {
  FaultMessage m;
  m.t_s = t_s;
  return m;
}

TEST(FaultModel, BernoulliRateWithinBinomialBound) {
  FaultRuleSpec rule;
  rule.bernoulli_p = 0.3;
  FaultEngine engine({.seed = 1, .include_discovery = false, .rules = {rule}});
  constexpr int kN = 100000;
  int lost = 0;
  for (int i = 0; i < kN; ++i) lost += engine.decide(user_message()).dropped ? 1 : 0;
  EXPECT_NEAR(lost / double{kN}, 0.3, 4.0 * std::sqrt(0.21 / kN));
}

TEST(FaultModel, SameSeedSameDecisions) {
  FaultRuleSpec rule;
  rule.bernoulli_p = 0.5;
  rule.jitter_ms = 3;
  FaultEngine a({.seed = 77, .include_discovery = false, .rules = {rule}});
  FaultEngine b({.seed = 77, .include_discovery = false, .rules = {rule}});
  for (int i = 0; i < 1000; ++i) {
    const auto da = a.decide(user_message());
    const auto db = b.decide(user_message());
    ASSERT_EQ(da.dropped, db.dropped);
    ASSERT_EQ(da.delay, db.delay);
  }
}

TEST(FaultModel, GilbertElliottFromBurstMessages) {
  const auto p = *gilbert_elliott_from_burst_messages(0.3, 10.0, 0.0, 1.0);
  EXPECT_DOUBLE_EQ(p.p_bad_to_good, 0.1);
  EXPECT_NEAR(p.stationary_loss(), 0.3, 1e-12);
  GilbertElliottLoss ge(p);
  FaultRng rng(3);
  constexpr int kN = 200000;
  int lost = 0, runs = 0;
  bool prev = false;
  for (int i = 0; i < kN; ++i) {
    const bool l = ge.lose(rng, 0.0);
    lost += l ? 1 : 0;
    if (l && !prev) ++runs;
    prev = l;
  }
  EXPECT_NEAR(lost / double{kN}, 0.3, 0.02);
  EXPECT_NEAR(lost / double(runs), 10.0, 0.5);  // mean loss run = 1 / p_bad_to_good
}

TEST(FaultModel, GilbertElliottContinuousTimeBursts) {
  // 100 Hz messages, mean bad time 1 s: loss runs of ~100 messages, loss rate 0.2.
  const auto p = *gilbert_elliott_from_burst_seconds(0.2, 1.0, 0.0, 1.0);
  GilbertElliottLoss ge(p);
  FaultRng rng(5);
  constexpr int kN = 400000;
  int lost = 0, runs = 0;
  bool prev = false;
  for (int i = 0; i < kN; ++i) {
    const bool l = ge.lose(rng, i * 0.01);
    lost += l ? 1 : 0;
    if (l && !prev) ++runs;
    prev = l;
  }
  EXPECT_NEAR(lost / double{kN}, 0.2, 0.03);
  EXPECT_NEAR(lost / double(runs) * 0.01, 1.0, 0.15);  // mean run, s
}

TEST(FaultModel, ImpossibleBurstHelpersAreRefused) {
  EXPECT_FALSE(gilbert_elliott_from_burst_messages(0.95, 2.0, 0.0, 1.0));  // p_gb > 1
  EXPECT_FALSE(gilbert_elliott_from_burst_messages(0.3, 0.5, 0.0, 1.0));   // burst < 1
  EXPECT_FALSE(gilbert_elliott_from_burst_seconds(1.0, 1.0, 0.0, 1.0));    // L = h
}

TEST(FaultModel, BlackoutWindowAndDiscoveryLeftAlone) {
  FaultRuleSpec rule;
  rule.blackouts = {{1.0, 0.5}};
  FaultEngine engine({.seed = 0, .include_discovery = false, .rules = {rule}});
  EXPECT_FALSE(engine.decide(user_message(0.99)).blacked_out);
  EXPECT_TRUE(engine.decide(user_message(1.0)).blacked_out);
  EXPECT_TRUE(engine.decide(user_message(1.49)).blacked_out);
  EXPECT_FALSE(engine.decide(user_message(1.5)).blacked_out);
  FaultMessage discovery = user_message(1.2);
  discovery.traffic = TrafficClass::kDiscovery;
  EXPECT_FALSE(engine.decide(discovery).matched);
  FaultEngine all({.seed = 0, .include_discovery = true, .rules = {rule}});
  EXPECT_TRUE(all.decide(discovery).blacked_out);
}

TEST(FaultModel, DelayJitterBoundsAndDirection) {
  FaultRuleSpec rule;
  rule.delay_ms = 50;
  rule.jitter_ms = 10;
  rule.jitter_shape = JitterShape::kNormal;
  FaultEngine engine({.seed = 2, .include_discovery = false, .rules = {rule}});
  for (int i = 0; i < 10000; ++i) {
    const double ms =
        std::chrono::duration<double, std::milli>(engine.decide(user_message()).delay).count();
    ASSERT_GE(ms, 40.0);
    ASSERT_LE(ms, 60.0);
  }
  FaultMessage received = user_message();
  received.direction = FaultDirection::kReceive;
  EXPECT_FALSE(engine.decide(received).matched);  // a SEND rule
}

TEST(FaultModel, TopicSelection) {
  FaultRuleSpec rule;
  rule.topics = {"a"};
  rule.bernoulli_p = 1.0;
  FaultEngine engine({.seed = 0, .include_discovery = false, .rules = {rule}});
  FaultMessage m = user_message();
  m.topics = {"b"};
  EXPECT_FALSE(engine.decide(m).dropped);
  m.topics = {"b", "a"};
  EXPECT_TRUE(engine.decide(m).dropped);
}

/// An RTPS datagram: header, INFO_TS, then DATA from `writer` to `reader` (little-endian).
std::vector<std::uint8_t> datagram(std::uint32_t reader, std::uint32_t writer) {
  std::vector<std::uint8_t> d = {'R', 'T', 'P', 'S', 2, 3, 1, 15};
  d.resize(20, 0xAB);  // guid prefix
  for (int b : {0x80, 0x01, 0x04, 0x00, 1, 2, 3, 4})
    d.push_back(static_cast<std::uint8_t>(b));  // vendor 0x80
  for (int b : {0x09, 0x01, 0x08, 0x00, 0, 0, 0, 0, 0, 0, 0, 0})
    d.push_back(static_cast<std::uint8_t>(b));  // INFO_TS
  const std::vector<std::uint8_t> head = {0x15, 0x05, 20, 0, 0, 0, 16, 0};
  d.insert(d.end(), head.begin(), head.end());
  for (int s = 24; s >= 0; s -= 8) d.push_back(static_cast<std::uint8_t>(reader >> s));
  for (int s = 24; s >= 0; s -= 8) d.push_back(static_cast<std::uint8_t>(writer >> s));
  d.resize(d.size() + 8, 0);  // sequence number
  return d;
}

TEST(RtpsClassifier, BuiltinVersusUserEntities) {
  const auto spdp = datagram(0x000100C7, 0x000100C2);
  const auto user = datagram(0, 0x00000103);
  const auto s = classify_rtps(spdp.data(), spdp.size());
  EXPECT_TRUE(s.rtps);
  EXPECT_EQ(s.traffic, TrafficClass::kDiscovery);
  const auto u = classify_rtps(user.data(), user.size());
  EXPECT_EQ(u.traffic, TrafficClass::kUserData);
  ASSERT_EQ(u.sender_entity_ids.size(), 1U);
  EXPECT_EQ(u.sender_entity_ids[0], 0x00000103U);
  const std::uint8_t junk[] = {'x', 'y'};
  EXPECT_FALSE(classify_rtps(junk, sizeof(junk)).rtps);
  // Truncated datagrams never read past the end.
  for (std::size_t n = 0; n < user.size(); ++n) (void)classify_rtps(user.data(), n);
}

}  // namespace
}  // namespace alongside::dds
