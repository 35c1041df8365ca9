// The fault profile loader (common/dds/fault_profile.h): strict text format, semantic checks
// naming file:line and field, the shipped examples, and the GE helper fields.
#include "common/dds/fault_profile.h"

#include <gtest/gtest.h>

#include <string>

namespace alongside::dds {
namespace {

/// Parses `text` and returns the error (what, line, field); fails the test if accepted.
FaultProfileError refused(const std::string& text) {
  try {
    parse_fault_profile(text, "test.pbtxt");
  } catch (const FaultProfileError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return FaultProfileError("", "", 0, "");
}

TEST(FaultProfile, ParsesEveryField) {
  const auto p = parse_fault_profile(R"(
seed: 9
include_discovery: true
epoch_unix_ns: 1700000000000000000
rule {
  name: "a"
  direction: SEND
  topic: "alongside/position_report"
  loss { gilbert_elliott { p_good_to_bad: 0.01 p_bad_to_good: 0.2 loss_in_bad: 0.9 } }
  delay_ms: 20
  jitter_ms: 5
  jitter_distribution: NORMAL
  duplicate_p: 0.1
  reorder_p: 0.05
  reorder_window_ms: 30
  blackout { start_s: 10 duration_s: 2 }
  blackout { start_s: 30 duration_s: 0.5 }
}
rule { direction: RECEIVE loss { bernoulli { p: 0.1 } } }
)",
                                     "t");
  EXPECT_EQ(p.seed(), 9U);
  ASSERT_EQ(p.rule_size(), 2);
  const FaultEngineConfig c = engine_config(p);
  EXPECT_TRUE(c.include_discovery);
  ASSERT_EQ(c.rules.size(), 2U);
  EXPECT_EQ(c.rules[0].name, "a");
  EXPECT_EQ(c.rules[1].name, "rule[1]");
  EXPECT_EQ(c.rules[1].direction, FaultDirection::kReceive);
  ASSERT_TRUE(c.rules[0].gilbert_elliott.has_value());
  EXPECT_DOUBLE_EQ(c.rules[0].gilbert_elliott->loss_in_bad, 0.9);
  EXPECT_DOUBLE_EQ(c.rules[0].gilbert_elliott->loss_in_good, 0.0);
  EXPECT_EQ(c.rules[0].jitter_shape, JitterShape::kNormal);
  EXPECT_EQ(c.rules[0].blackouts.size(), 2U);
  EXPECT_DOUBLE_EQ(*c.rules[1].bernoulli_p, 0.1);
}

TEST(FaultProfile, UnknownFieldNamesLineAndField) {
  const auto e = refused("seed: 1\nrule {\n  delay_ms: 3\n  jiter_ms: 2\n}\n");
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "jiter_ms");
  EXPECT_NE(std::string(e.what()).find("test.pbtxt:4"), std::string::npos) << e.what();
}

TEST(FaultProfile, SemanticErrorsNameLineAndField) {
  struct Case {
    const char* text;
    int line;
    const char* field;
  };
  const Case cases[] = {
      {"rule {\n loss { bernoulli { p: 1.5 } }\n}\n", 2, "rule[0].loss.bernoulli.p"},
      {"rule {\n loss { bernoulli { p: -0.1 } }\n}\n", 2, "rule[0].loss.bernoulli.p"},
      {"rule {\n delay_ms: -1\n}\n", 2, "rule[0].delay_ms"},
      {"rule {\n jitter_ms: -1\n}\n", 2, "rule[0].jitter_ms"},
      {"rule {}\nrule {\n duplicate_p: 2\n}\n", 3, "rule[1].duplicate_p"},
      {"rule {\n reorder_p: 0.5\n}\n", 1, "rule[0].reorder_window_ms"},
      {"rule {\n blackout { start_s: 1\n duration_s: 0 }\n}\n", 3,
       "rule[0].blackout[0].duration_s"},
      {"rule {\n blackout { start_s: -1 duration_s: 1 }\n}\n", 2, "rule[0].blackout[0].start_s"},
      {"rule {\n direction: RECEIVE\n topic: \"x\"\n}\n", 3, "rule[0].topic"},
      {"seed: 3\n", 1, "rule"},
      {"rule { loss {\n gilbert_elliott { loss_rate: 0.3 } } }\n", 2,
       "rule[0].loss.gilbert_elliott"},
      {"rule { loss { gilbert_elliott {\n loss_rate: 0.95\n mean_burst_messages: 2 } } }\n", 3,
       "rule[0].loss.gilbert_elliott.mean_burst_messages"},
      {"rule { loss { gilbert_elliott {\n p_good_to_bad: 0.1\n p_bad_to_good: 1.2 } } }\n", 3,
       "rule[0].loss.gilbert_elliott.p_bad_to_good"},
  };
  for (const Case& c : cases) {
    const auto e = refused(c.text);
    EXPECT_EQ(e.field(), c.field) << c.text << "\n" << e.what();
    EXPECT_EQ(e.line(), c.line) << c.text << "\n" << e.what();
  }
}

TEST(FaultProfile, LossAbove100PercentSaysSo) {
  const auto e = refused("rule { loss { bernoulli { p: 1.5 } } }\n");
  EXPECT_NE(std::string(e.what()).find("above 1"), std::string::npos) << e.what();
}

TEST(FaultProfile, MissingFileIsRefused) {
  EXPECT_THROW(load_fault_profile("/nonexistent/x.pbtxt"), FaultProfileError);
}

TEST(FaultProfile, ShippedExamplesLoad) {
  for (const char* name : {"loss30", "bursts_1s", "blackout_2s", "late_300ms"}) {
    const std::string path = std::string(ALONGSIDE_FAULTS_DIR) + "/" + name + ".pbtxt";
    EXPECT_NO_THROW({
      const auto p = load_fault_profile(path);
      EXPECT_GE(p.rule_size(), 1) << path;
    }) << path;
  }
}

TEST(FaultProfile, BurstHelpersResolveToChains) {
  const auto p = parse_fault_profile(
      "rule { loss { gilbert_elliott { loss_rate: 0.2 mean_burst_s: 1 } } }\n", "t");
  const auto ge = *engine_config(p).rules[0].gilbert_elliott;
  EXPECT_TRUE(ge.continuous);
  EXPECT_DOUBLE_EQ(ge.rate_bad_to_good_per_s, 1.0);
  EXPECT_NEAR(ge.stationary_loss(), 0.2, 1e-12);
}

}  // namespace
}  // namespace alongside::dds
