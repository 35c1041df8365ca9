#include "common/config/scenario_loader.h"

#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace alongside::config {
namespace {

testing::AssertionResult Contains(const std::string& haystack, const std::string& needle) {
  if (haystack.find(needle) != std::string::npos) return testing::AssertionSuccess();
  return testing::AssertionFailure() << "\"" << needle << "\" not found in:\n" << haystack;
}

// A small valid scenario with known line numbers (listed below it). The raw-string delimiter is
// not "pb" so that clang-format leaves the text, and so its line numbers, alone.
constexpr char kMinimal[] = R"txt(duration_s: 10
control_rate_hz: 100
plant_rate_hz: 200
leader {
  model: CYBERSHIP_III
  initial_pose { north_m: 0 east_m: 0 heading_rad: 0 }
}
follower {
  model: CYBERSHIP_II
  initial_pose { north_m: -1 east_m: 1 heading_rad: 0 }
}
reference {
  distance_m: 1
  bearing_rad: 1.5707963267948966
}
coordination {
  scheme: OBSERVER_CONTROLLER
  feedback: OUTPUT
  gains {
    kp { diag: [1, 1, 1] }
    kd { diag: [1, 1, 1] }
    l1 { diag: [1, 1, 1] }
    l2 { diag: [1, 1, 1] }
  }
}
)txt";
// Lines: 1 duration_s, 3 plant_rate_hz, 6 leader.initial_pose, 9 follower.model,
// 10 follower.initial_pose, 12 reference, 13 reference.distance_m, 16 coordination,
// 17 coordination.scheme, 19 coordination.gains, 20 coordination.gains.kp.

std::string TestDir() {
  const std::filesystem::path dir =
      std::filesystem::path(testing::TempDir()) / "alongside_config_test";
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::string WriteFile(const std::string& name, const std::string& contents) {
  const std::string path = (std::filesystem::path(TestDir()) / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << contents;
  return path;
}

// `text` with the first occurrence of `from` replaced by `to` (which must exist).
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "missing \"" << from << "\"";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// Runs `load`, which must throw ConfigError, and returns the error.
ConfigError ExpectError(const std::function<void()>& load) {
  try {
    load();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a ConfigError";
  return ConfigError("no error");
}

Scenario ParseUnvalidated(const std::string& text) {
  Scenario s;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &s));
  return s;
}

// ---------------------------------------------------------------------------------------------
// Builtin scenarios.

TEST(BuiltinScenarioTest, IdsAreTheThesisTables) {
  EXPECT_EQ(builtin_scenario_ids(),
            (std::vector<std::string>{"ais.oc", "ais.oc.10hz", "ais.oc.8kn", "ais.vv",
                                      "ais.vv.10hz", "ais.vv.8kn", "t3.1", "t3.2", "t3.3", "t4.1",
                                      "t4.2", "t4.4", "t4.4m", "t5.1", "t5.2"}));
}

bool IsAisRateScenario(const std::string& id) { return id.rfind("ais.", 0) == 0; }

constexpr double kPiForAis = 3.14159265358979323846;

class EveryBuiltinTest : public testing::TestWithParam<std::string> {};

TEST_P(EveryBuiltinTest, LoadsAndValidates) {
  const Scenario s = load_builtin_scenario(GetParam());
  EXPECT_EQ(s.id(), GetParam());
  EXPECT_EQ(s.seed(), 1u);
  if (IsAisRateScenario(GetParam())) {
    // The full-scale AIS-rate family (docs/ais_rate.md): both ships Froude-scaled 1:70 in sea
    // water, the thesis's gains scaled from model scale, 20 Hz control.
    EXPECT_EQ(s.control_rate_hz(), 20);
    EXPECT_EQ(s.plant_rate_hz(), 40);
    EXPECT_EQ(s.leader().froude_scale(), 70);
    EXPECT_EQ(s.follower().froude_scale(), 70);
    EXPECT_EQ(s.follower().froude_density_ratio(), 1.025);
    EXPECT_EQ(s.coordination().gains_froude_scale(), 70);
    EXPECT_EQ(s.reference().distance_m(), 50);
    EXPECT_EQ(s.reference().bearing_rad(), 1.5707963267948966);
    EXPECT_TRUE(s.has_link());
    const bool ten_hz = GetParam().ends_with(".10hz");
    EXPECT_EQ(s.link().has_ais(), !ten_hz);
    if (ten_hz) {
      EXPECT_EQ(s.link().report_period_s(), 0.1);
    } else {
      // AisReporting's defaults are filled: class A intervals, the codec, 1 Hz fixes, stamps
      // from the UTC second.
      EXPECT_TRUE(s.link().ais().class_a_intervals());
      EXPECT_TRUE(s.link().ais().quantize());
      EXPECT_TRUE(s.link().ais().fix_on_utc_second());
      EXPECT_EQ(s.link().ais().time_stamp(), UTC_SECOND);
      EXPECT_DOUBLE_EQ(s.link().ais().changing_course_rate_rad_s(), 5.0 * kPiForAis / 180.0 / 30.0);
      EXPECT_EQ(s.link().jitter_s(), 1);
    }
    EXPECT_TRUE(Contains(builtin_scenario_text(GetParam()), "Froude"));
  } else if (s.has_manipulator()) {
    EXPECT_EQ(s.coordination().scheme(), VIRTUAL_VEHICLE);
    EXPECT_EQ(s.manipulator().leader_arm(), THESIS_LEADER_ARM);
    EXPECT_EQ(s.manipulator().follower_arm(), THESIS_FOLLOWER_ARM);
    EXPECT_TRUE(Contains(builtin_scenario_text(GetParam()), "Sec. 4.4.4"));
  } else {
    EXPECT_EQ(s.control_rate_hz(), 100);
    EXPECT_EQ(s.plant_rate_hz(), 200);
    EXPECT_EQ(s.leader().model(), CYBERSHIP_III);
    EXPECT_EQ(s.follower().model(), CYBERSHIP_II);
    EXPECT_FALSE(s.follower().thrust_limits().enabled());
    EXPECT_EQ(gain_matrix(s.leader().autopilot().kp()), 0.25 * Eigen::Matrix3d::Identity());
    EXPECT_EQ(gain_matrix(s.leader().autopilot().kd()), Eigen::Matrix3d::Identity());
    EXPECT_TRUE(s.coordination().estimator().has_initial_pose());
    EXPECT_EQ(s.coordination().estimator().initial_velocity_n().x(), 0);
    // The text is what --print-scenario prints; it documents its sources.
    EXPECT_TRUE(Contains(builtin_scenario_text(GetParam()), "Table"));
  }
  // Loading through load_scenario and from a file gives the same scenario.
  const std::string path = WriteFile(GetParam() + ".pbtxt", builtin_scenario_text(GetParam()));
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(s, load_scenario(path)));
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(s, load_scenario(GetParam())));
}

INSTANTIATE_TEST_SUITE_P(All, EveryBuiltinTest, testing::ValuesIn(builtin_scenario_ids()),
                         [](const auto& test_info) {
                           std::string name = test_info.param;
                           for (char& c : name) {
                             if (c == '.') c = '_';
                           }
                           return name;
                         });

struct BuiltinValues {
  std::string id;
  double duration_s;
  Feedback feedback;
  Eigen::Vector3d kp;
  Eigen::Vector3d l2;
  double distance_m;
  double bearing_rad;
  double leader_heading_rad;
  double follower_heading_rad;
  int plan_size;
};

class BuiltinValuesTest : public testing::TestWithParam<BuiltinValues> {};

TEST_P(BuiltinValuesTest, MatchTheTable) {
  const BuiltinValues& want = GetParam();
  const Scenario s = load_builtin_scenario(want.id);
  EXPECT_EQ(s.duration_s(), want.duration_s);
  EXPECT_EQ(s.coordination().feedback(), want.feedback);
  EXPECT_EQ(gain_matrix(s.coordination().gains().kp()).diagonal(), want.kp);
  EXPECT_EQ(gain_matrix(s.coordination().gains().l2()).diagonal(), want.l2);
  EXPECT_EQ(s.reference().distance_m(), want.distance_m);
  EXPECT_EQ(s.reference().bearing_rad(), want.bearing_rad);
  EXPECT_DOUBLE_EQ(s.leader().initial_pose().heading_rad(), want.leader_heading_rad);
  EXPECT_DOUBLE_EQ(s.follower().initial_pose().heading_rad(), want.follower_heading_rad);
  EXPECT_EQ(s.leader().plan_size(), want.plan_size);
  EXPECT_EQ(s.coordination().gains().has_lambda(), want.feedback == STATE);
  if (want.plan_size > 0) {
    // The leader starts on the sine's tangent.
    const SineTrack& sine = s.leader().plan(0).sine();
    const double aw = sine.amplitude_m() * sine.frequency_rad_s();
    EXPECT_DOUBLE_EQ(s.leader().initial_pose().heading_rad(), std::atan2(aw, sine.speed_m_s()));
    EXPECT_DOUBLE_EQ(s.leader().initial_velocity().surge_m_s(), std::hypot(aw, sine.speed_m_s()));
  }
}

constexpr double kPi = 3.14159265358979323846;

INSTANTIATE_TEST_SUITE_P(
    Tables, BuiltinValuesTest,
    testing::Values(
        BuiltinValues{
            "t3.1", 300, STATE, {1, 1, 1}, {13, 13, 13}, 0, 0, std::atan(2.0 / 3.0), kPi / 4, 1},
        BuiltinValues{"t3.2", 120, OUTPUT, {35, 15, 5}, {10, 10, 10}, 1, kPi / 2, 0, -kPi / 4, 0},
        BuiltinValues{
            "t3.3", 300, OUTPUT, {100, 40, 10}, {100, 100, 5}, 1, kPi / 2, std::atan(0.5), 0, 1},
        BuiltinValues{
            "t5.1", 300, STATE, {20, 50, 20}, {41, 41, 21}, 1, -kPi / 2, kPi / 4, kPi / 4, 1}),
    [](const auto& test_info) { return "t" + std::to_string(test_info.index); });

TEST(BuiltinScenarioTest, IdsAreCaseInsensitive) {
  EXPECT_EQ(load_builtin_scenario("T5.1").id(), "t5.1");
  EXPECT_EQ(load_scenario(" T3.2").id(), "t3.2");
}

TEST(BuiltinScenarioTest, UnknownIdListsTheBuiltins) {
  const ConfigError e = ExpectError([] { load_builtin_scenario("t9.9"); });
  EXPECT_TRUE(Contains(e.what(), "t9.9"));
  EXPECT_TRUE(Contains(e.what(), "t3.1, t3.2, t3.3, t4.1, t4.2, t4.4, t4.4m, t5.1, t5.2"));
  EXPECT_THROW(builtin_scenario_text("nope"), ConfigError);
  EXPECT_TRUE(Contains(ExpectError([] { load_scenario("no_such_file.pbtxt"); }).what(),
                       "neither a builtin scenario"));
}

// ---------------------------------------------------------------------------------------------
// Defaults.

TEST(DefaultsTest, FilledAfterLoading) {
  const Scenario s = load_builtin_scenario("t5.1");
  ASSERT_TRUE(s.has_environment());
  EXPECT_TRUE(s.environment().bias().has_noise_clip_sigmas());
  EXPECT_EQ(s.environment().bias().noise_clip_sigmas(), 3);
  EXPECT_EQ(s.environment().measurement().noise_clip_sigmas(), 3);
  EXPECT_TRUE(s.environment().current().mean_n().has_x());
  EXPECT_EQ(s.environment().current().mean_n().x(), 0);
  ASSERT_TRUE(s.has_control_model());
  EXPECT_EQ(s.control_model().parameter_scale(), 1);
  EXPECT_TRUE(s.control_model().has_linear_damping_only());
  EXPECT_FALSE(s.control_model().linear_damping_only());
  ASSERT_TRUE(s.follower().has_thrust_limits());
  EXPECT_TRUE(s.follower().thrust_limits().has_enabled());
  EXPECT_FALSE(s.follower().thrust_limits().enabled());
  EXPECT_EQ(s.follower().thrust_limits().surge_n(), 2.0);
  EXPECT_EQ(s.follower().thrust_limits().sway_n(), 1.5);
  EXPECT_TRUE(s.follower().initial_velocity().has_yaw_rate_rad_s());
  EXPECT_TRUE(s.leader().initial_velocity().has_sway_m_s());
  EXPECT_TRUE(s.leader().plan(0).sine().has_phase_rad());
  EXPECT_TRUE(s.leader().autopilot().has_thrust_limits());
  // Oneof members are not created by defaulting.
  EXPECT_FALSE(s.leader().plan(0).has_hold());
}

TEST(DefaultsTest, LeaderAutopilotAndEstimator) {
  const Scenario s = load_scenario_file(WriteFile("minimal.pbtxt", kMinimal));
  ASSERT_TRUE(s.leader().has_autopilot());
  EXPECT_EQ(gain_matrix(s.leader().autopilot().kp()), 0.25 * Eigen::Matrix3d::Identity());
  EXPECT_EQ(gain_matrix(s.leader().autopilot().kd()), Eigen::Matrix3d::Identity());
  EXPECT_EQ(s.reference().heading_offset_rad(), 0);
  EXPECT_TRUE(s.reference().has_heading_offset_rad());
  ASSERT_TRUE(s.coordination().has_estimator());
  EXPECT_TRUE(s.coordination().estimator().initial_velocity_n().has_z());
  // Pose has no defaults (all of it is required), so an absent one stays absent.
  EXPECT_FALSE(s.coordination().estimator().has_initial_pose());
}

// ---------------------------------------------------------------------------------------------
// Errors in files.

struct FileErrorCase {
  std::string name;
  std::string from;  // Edit applied to kMinimal.
  std::string to;
  std::vector<std::string> overrides;
  std::string path;                     // Expected field_path().
  int line;                             // Expected line().
  std::vector<std::string> substrings;  // Expected in what().
};

class FileErrorTest : public testing::TestWithParam<FileErrorCase> {};

TEST_P(FileErrorTest, ReportsSourceLineAndPath) {
  const FileErrorCase& c = GetParam();
  const std::string file = WriteFile(c.name + ".pbtxt", Replace(kMinimal, c.from, c.to));
  const ConfigError e = ExpectError([&] { load_scenario_file(file, c.overrides); });
  EXPECT_EQ(e.source(), file);
  EXPECT_EQ(e.line(), c.line) << e.what();
  EXPECT_EQ(e.field_path(), c.path) << e.what();
  EXPECT_TRUE(Contains(e.what(), file + ":" + std::to_string(c.line) + ":"));
  for (const std::string& s : c.substrings) EXPECT_TRUE(Contains(e.what(), s));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, FileErrorTest,
    testing::Values(
        FileErrorCase{"UnknownField",
                      "plant_rate_hz: 200\n",
                      "plant_rate_hz: 200\nbogus_field: 1\n",
                      {},
                      "",
                      4,
                      {"bogus_field", ":4:1: Message type"}},
        FileErrorCase{"UnknownNestedField",
                      "distance_m: 1\n",
                      "distance_m: 1\n  range_m: 2\n",
                      {},
                      "",
                      14,
                      {"range_m", "alongside.config.Reference"}},
        FileErrorCase{"UnknownEnumValue",
                      "model: CYBERSHIP_II\n",
                      "model: CYBERSHIP_IV\n",
                      {},
                      "",
                      9,
                      {"CYBERSHIP_IV", ":9:10: Unknown enumeration value"}},
        FileErrorCase{"SyntaxError", "distance_m: 1", "distance_m 1 }", {}, "", 13, {}},
        FileErrorCase{"MissingTopLevel",
                      "duration_s: 10\n",
                      "",
                      {},
                      "duration_s",
                      1,
                      {"required field is missing"}},
        FileErrorCase{"MissingNested",
                      "initial_pose { north_m: -1 east_m: 1",
                      "initial_pose { east_m: 1",
                      {},
                      "follower.initial_pose.north_m",
                      10,
                      {"required field is missing"}},
        FileErrorCase{"MissingRequiredEnum",
                      "  model: CYBERSHIP_II\n",
                      "",
                      {},
                      "follower.model",
                      8,
                      {"CYBERSHIP_II, CYBERSHIP_III"}},
        FileErrorCase{"UnspecifiedEnum",
                      "scheme: OBSERVER_CONTROLLER",
                      "scheme: SCHEME_UNSPECIFIED",
                      {},
                      "coordination.scheme",
                      17,
                      {"required"}},
        FileErrorCase{"OutOfRange",
                      "distance_m: 1",
                      "distance_m: -1",
                      {},
                      "reference.distance_m",
                      13,
                      {"reference.distance_m: value -1 is out of range (allowed: [0, 10000] m)"}},
        FileErrorCase{"ExclusiveBound",
                      "duration_s: 10",
                      "duration_s: 0",
                      {},
                      "duration_s",
                      1,
                      {"value 0 is out of range (allowed: (0, 1e+06] s)"}},
        FileErrorCase{"NanInFile",
                      "distance_m: 1",
                      "distance_m: nan",
                      {},
                      "reference.distance_m",
                      13,
                      {"not a finite number"}},
        FileErrorCase{"PlantRateNotMultiple",
                      "plant_rate_hz: 200",
                      "plant_rate_hz: 150",
                      {},
                      "plant_rate_hz",
                      3,
                      {"150 Hz is not an integer multiple of control_rate_hz 100 Hz"}},
        FileErrorCase{"PlantRateSlower",
                      "plant_rate_hz: 200",
                      "plant_rate_hz: 50",
                      {},
                      "plant_rate_hz",
                      3,
                      {"not an integer multiple"}},
        FileErrorCase{"GainNotPositiveDefinite",
                      "kp { diag: [1, 1, 1] }",
                      "kp { diag: [1, 0, 1] }",
                      {},
                      "coordination.gains.kp",
                      20,
                      {"coordination.gains.kp: not positive definite (eigenvalues 0, 1, 1)"}},
        FileErrorCase{"FullGainNotPositiveDefinite",
                      "kp { diag: [1, 1, 1] }",
                      "kp { full: [1, 2, 0, 2, 1, 0, 0, 0, 1] }",
                      {},
                      "coordination.gains.kp",
                      20,
                      {"not positive definite (eigenvalues -1, 1, 3)"}},
        FileErrorCase{"FullGainNotSymmetric",
                      "kp { diag: [1, 1, 1] }",
                      "kp { full: [1, 0.5, 0, 0, 1, 0, 0, 0, 1] }",
                      {},
                      "coordination.gains.kp",
                      20,
                      {"not symmetric: full[1] = 0.5 but full[3] = 0"}},
        FileErrorCase{"GainBothForms",
                      "kp { diag: [1, 1, 1] }",
                      "kp { diag: [1, 1, 1] full: [1, 0, 0, 0, 1, 0, 0, 0, 1] }",
                      {},
                      "coordination.gains.kp",
                      20,
                      {"exactly one of diag and full"}},
        FileErrorCase{"GainWrongSize",
                      "kp { diag: [1, 1, 1] }",
                      "kp { diag: [1, 1] }",
                      {},
                      "coordination.gains.kp.diag",
                      20,
                      {"has 2 elements (allowed: 0 or 3)"}},
        FileErrorCase{"GainMissing",
                      "    kp { diag: [1, 1, 1] }\n",
                      "",
                      {},
                      "coordination.gains.kp",
                      19,
                      {"required field is missing"}},
        FileErrorCase{"LambdaNeededForState",
                      "feedback: OUTPUT",
                      "feedback: STATE",
                      {},
                      "coordination.gains.lambda",
                      19,
                      {"needed for scheme OBSERVER_CONTROLLER with feedback STATE"}},
        FileErrorCase{
            "VirtualVehicleOutputNeedsFilterGains",
            "scheme: OBSERVER_CONTROLLER",
            "scheme: VIRTUAL_VEHICLE",
            {},
            "coordination.gains.a",
            19,
            {"needed for scheme VIRTUAL_VEHICLE with feedback OUTPUT", "coordination.gains.b"}},
        FileErrorCase{"VirtualVehicleFilterGainMustBeDiagonal",
                      "feedback: OUTPUT",
                      "feedback: OUTPUT",
                      {"coordination.scheme=VIRTUAL_VEHICLE", "coordination.gains.a.diag=[1,1,1]",
                       "coordination.gains.b.full=[2,1,0,1,2,0,0,0,2]"},
                      "coordination.gains.b",
                      19,
                      {"must be diagonal"}},
        FileErrorCase{"SetpointChangeUnderMinimumSeparation",
                      "  bearing_rad: 1.5707963267948966\n}\n",
                      "  bearing_rad: 1.5707963267948966\n  min_separation_m: 0.8\n}\n"
                      "setpoint_changes { at_s: 5 distance_m: 0.5 bearing_rad: 1.5 }\n",
                      {},
                      "setpoint_changes[0].distance_m",
                      17,
                      {"under reference.min_separation_m 0.8 m", "refused"}},
        FileErrorCase{"EmptyManoeuvre",
                      "  model: CYBERSHIP_III\n",
                      "  model: CYBERSHIP_III\n  plan {}\n",
                      {},
                      "leader.plan[0]",
                      6,
                      {"exactly one of sine, straight, turn, speed_change, hold must be set"}},
        FileErrorCase{"ManoeuvreFieldMissing",
                      "  model: CYBERSHIP_III\n",
                      "  model: CYBERSHIP_III\n  plan { hold {} }\n",
                      {},
                      "leader.plan[0].hold.duration_s",
                      6,
                      {"required field is missing"}},
        FileErrorCase{"DuplicateField",
                      "duration_s: 10\n",
                      "duration_s: 10\nduration_s: 20\n",
                      {},
                      "",
                      2,
                      {"duration_s"}}),
    [](const auto& test_info) { return test_info.param.name; });

TEST(FileErrorTest, AllErrorsAreReportedOnePerLine) {
  std::string text = Replace(kMinimal, "distance_m: 1", "distance_m: -1");
  text = Replace(text, "plant_rate_hz: 200", "plant_rate_hz: 150");
  text = Replace(text, "kd { diag: [1, 1, 1] }", "kd { diag: [1, 0, 1] }");
  text = Replace(text, "l1 { diag: [1, 1, 1] }", "l1 { diag: [1, -1, 1] }");
  const std::string file = WriteFile("many.pbtxt", text);
  const ConfigError e = ExpectError([&] { load_scenario_file(file); });
  const std::string what = e.what();
  EXPECT_EQ(std::count(what.begin(), what.end(), '\n'), 3) << what;
  EXPECT_TRUE(Contains(what, file + ":13: reference.distance_m: value -1"));
  EXPECT_TRUE(Contains(what, file + ":21: coordination.gains.kd: not positive definite"));
  // An invalid element is reported once, without a follow-up matrix error.
  EXPECT_TRUE(Contains(what, file + ":22: coordination.gains.l1.diag[1]: value -1"));
  EXPECT_FALSE(Contains(what, "coordination.gains.l1: not positive definite"));
  EXPECT_TRUE(Contains(what, file + ":3: plant_rate_hz"));
  // The accessors describe the first error.
  EXPECT_EQ(e.field_path(), "reference.distance_m");
  EXPECT_EQ(e.line(), 13);
}

TEST(FileErrorTest, UnknownExtensionAndMissingFile) {
  EXPECT_TRUE(Contains(ExpectError([] { load_scenario_file(WriteFile("x.yaml", "a: 1")); }).what(),
                       "unknown scenario file extension \".yaml\""));
  const ConfigError e = ExpectError([] { load_scenario_file(TestDir() + "/missing.pbtxt"); });
  EXPECT_TRUE(Contains(e.what(), "cannot open file"));
}

TEST(FileErrorTest, OtherTextExtensions) {
  EXPECT_EQ(load_scenario_file(WriteFile("m.txtpb", kMinimal)).duration_s(), 10);
  EXPECT_EQ(load_scenario_file(WriteFile("m.textproto", kMinimal)).duration_s(), 10);
}

// ---------------------------------------------------------------------------------------------
// Overrides.

TEST(OverrideTest, NestedScalar) {
  const Scenario s = load_builtin_scenario("t5.1", {"reference.distance_m=3"});
  EXPECT_EQ(s.reference().distance_m(), 3);
  EXPECT_EQ(load_builtin_scenario("t5.1", {"leader.initial_pose.heading_rad = 0.5"})
                .leader()
                .initial_pose()
                .heading_rad(),
            0.5);
}

TEST(OverrideTest, RepeatedAsBracketedOrPlainList) {
  for (const std::string value : {"[20,50,30]", "20, 50, 30", "[ 20 , 50 , 30 ]"}) {
    const Scenario s = load_builtin_scenario("t5.1", {"coordination.gains.kp.diag=" + value});
    EXPECT_EQ(gain_matrix(s.coordination().gains().kp()).diagonal(), Eigen::Vector3d(20, 50, 30))
        << value;
  }
}

TEST(OverrideTest, ReplacesOneGainFormByAnother) {
  const Scenario s = load_builtin_scenario(
      "t5.1", {"coordination.gains.kp.diag=[]", "coordination.gains.kp.full=2,0,0,0,3,0,0,0,4"});
  EXPECT_EQ(gain_matrix(s.coordination().gains().kp()).diagonal(), Eigen::Vector3d(2, 3, 4));
}

TEST(OverrideTest, RepeatedElement) {
  const Scenario s = load_builtin_scenario("t5.1", {"coordination.gains.kp.diag[1]=7"});
  EXPECT_EQ(gain_matrix(s.coordination().gains().kp()).diagonal(), Eigen::Vector3d(20, 7, 20));
}

TEST(OverrideTest, IndexedPlanElement) {
  const Scenario s = load_builtin_scenario("t5.1", {"leader.plan[0].sine.speed_m_s=0.2"});
  EXPECT_EQ(s.leader().plan(0).sine().speed_m_s(), 0.2);
  EXPECT_EQ(s.leader().plan(0).sine().amplitude_m(), 1);
}

TEST(OverrideTest, IndexEqualToSizeAppends) {
  const Scenario s = load_builtin_scenario("t5.1", {"leader.plan[1].hold.duration_s=5"});
  ASSERT_EQ(s.leader().plan_size(), 2);
  EXPECT_EQ(s.leader().plan(1).hold().duration_s(), 5);
}

TEST(OverrideTest, EnumByNameCaseInsensitive) {
  EXPECT_EQ(
      load_builtin_scenario("t5.1", {"coordination.feedback=OUTPUT"}).coordination().feedback(),
      OUTPUT);
  EXPECT_EQ(
      load_builtin_scenario("t5.1", {"coordination.feedback=output"}).coordination().feedback(),
      OUTPUT);
}

TEST(OverrideTest, BoolAndInteger) {
  const Scenario s =
      load_builtin_scenario("t5.1", {"follower.thrust_limits.enabled=true", "seed=42"});
  EXPECT_TRUE(s.follower().thrust_limits().enabled());
  EXPECT_EQ(s.follower().thrust_limits().surge_n(), 2.0);  // Defaults still fill the rest.
  EXPECT_EQ(s.seed(), 42u);
}

TEST(OverrideTest, AppliesToFiles) {
  const Scenario s =
      load_scenario_file(WriteFile("override.pbtxt", kMinimal), {"reference.distance_m=2.5"});
  EXPECT_EQ(s.reference().distance_m(), 2.5);
}

TEST(OverrideTest, FixesAnInvalidFile) {
  // Overrides apply before validation.
  const std::string file =
      WriteFile("fixable.pbtxt", Replace(kMinimal, "distance_m: 1", "distance_m: -1"));
  EXPECT_EQ(load_scenario_file(file, {"reference.distance_m=1"}).reference().distance_m(), 1);
}

struct OverrideErrorCase {
  std::string name;
  std::string override_text;
  std::string path;
  std::vector<std::string> substrings;
};

class OverrideErrorTest : public testing::TestWithParam<OverrideErrorCase> {};

TEST_P(OverrideErrorTest, NamesTheOverride) {
  const OverrideErrorCase& c = GetParam();
  const ConfigError e = ExpectError([&] { load_builtin_scenario("t5.1", {c.override_text}); });
  EXPECT_EQ(e.source(), "--set " + c.override_text);
  EXPECT_EQ(e.line(), 0);
  EXPECT_EQ(e.field_path(), c.path) << e.what();
  EXPECT_TRUE(Contains(e.what(), "--set " + c.override_text + ": "));
  for (const std::string& s : c.substrings) EXPECT_TRUE(Contains(e.what(), s));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, OverrideErrorTest,
    testing::Values(
        OverrideErrorCase{"Nan",
                          "reference.distance_m=nan",
                          "reference.distance_m",
                          {"value nan is not a finite number"}},
        OverrideErrorCase{"Infinity",
                          "leader.plan[0].sine.speed_m_s=inf",
                          "leader.plan[0].sine.speed_m_s",
                          {"value inf is not a finite number"}},
        OverrideErrorCase{"OutOfRange",
                          "reference.distance_m=-3",
                          "reference.distance_m",
                          {"value -3 is out of range (allowed: [0, 10000] m)"}},
        OverrideErrorCase{"ElementOutOfRange",
                          "coordination.gains.kp.diag=[1,-2,3]",
                          "coordination.gains.kp.diag[1]",
                          {"value -2 is out of range"}},
        OverrideErrorCase{"UnknownLeaf",
                          "reference.distnce_m=1",
                          "reference.distnce_m",
                          {"unknown field \"distnce_m\" in alongside.config.Reference",
                           "distance_m, bearing_rad, heading_offset_rad"}},
        OverrideErrorCase{"UnknownMiddle",
                          "refrence.distance_m=1",
                          "refrence",
                          {"unknown field \"refrence\" in alongside.config.Scenario"}},
        OverrideErrorCase{"UnparsableDouble",
                          "reference.distance_m=abc",
                          "reference.distance_m",
                          {"cannot parse \"abc\" as double (expected a number in m)"}},
        OverrideErrorCase{"TrailingGarbage",
                          "reference.distance_m=3m",
                          "reference.distance_m",
                          {"cannot parse \"3m\" as double"}},
        OverrideErrorCase{"UnparsableElement",
                          "coordination.gains.kp.diag=[1,x,1]",
                          "coordination.gains.kp.diag",
                          {"cannot parse element 1 \"x\" as double"}},
        OverrideErrorCase{
            "UnparsableEnum",
            "coordination.feedback=bogus",
            "coordination.feedback",
            {"cannot parse \"bogus\" as enum", "one of FEEDBACK_UNSPECIFIED, STATE, OUTPUT"}},
        OverrideErrorCase{"UnparsableInteger", "seed=-1", "seed", {"as uint64"}},
        OverrideErrorCase{"IndexOutOfRange",
                          "leader.plan[5].sine.speed_m_s=1",
                          "leader.plan",
                          {"index 5 out of range"}},
        OverrideErrorCase{"MissingIndex",
                          "leader.plan.sine.speed_m_s=1",
                          "leader.plan",
                          {"is repeated; select an element"}},
        OverrideErrorCase{
            "IndexOnSingular", "reference[0].distance_m=1", "reference", {"is not repeated"}},
        OverrideErrorCase{"ScalarHasNoFields", "duration_s.x=1", "duration_s", {"not a message"}},
        OverrideErrorCase{"MessageLeaf", "reference=1", "reference", {"is a message"}},
        OverrideErrorCase{"NoEquals", "reference.distance_m", "", {"expected path=value"}},
        OverrideErrorCase{"MalformedPath", "reference..distance_m=1", "", {"malformed field path"}},
        OverrideErrorCase{"BreaksSemanticRule",
                          "plant_rate_hz=250",
                          "plant_rate_hz",
                          {"not an integer multiple"}}),
    [](const auto& test_info) { return test_info.param.name; });

// ---------------------------------------------------------------------------------------------
// JSON.

std::string ToJson(const Scenario& s, bool proto_names) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = proto_names;
  std::string json;
  EXPECT_TRUE(google::protobuf::util::MessageToJsonString(s, &json, options).ok());
  return json;
}

TEST(JsonTest, LoadsEqualToTheTextFormat) {
  const Scenario raw = ParseUnvalidated(builtin_scenario_text("t5.1"));
  const Scenario expected = load_builtin_scenario("t5.1");
  for (const bool proto_names : {true, false}) {
    const std::string file = WriteFile("t5_1.json", ToJson(raw, proto_names));
    EXPECT_TRUE(
        google::protobuf::util::MessageDifferencer::Equals(expected, load_scenario_file(file)))
        << proto_names;
  }
}

TEST(JsonTest, OverridesApply) {
  const std::string file =
      WriteFile("t3_2.json", ToJson(ParseUnvalidated(builtin_scenario_text("t3.2")), true));
  EXPECT_EQ(load_scenario_file(file, {"reference.distance_m=2"}).reference().distance_m(), 2);
}

constexpr char kJson[] = R"({
  "duration_s": 10,
  "control_rate_hz": 100,
  "plant_rate_hz": 200,
  "leader": {
    "model": "CYBERSHIP_III",
    "initialPose": {"north_m": 0, "east_m": 0, "heading_rad": 0}
  },
  "follower": {
    "model": "CYBERSHIP_II",
    "initial_pose": {"north_m": -1, "east_m": 1, "heading_rad": 0}
  },
  "reference": {
    "distance_m": 1,
    "bearing_rad": 1.5707963267948966
  },
  "coordination": {
    "scheme": "OBSERVER_CONTROLLER",
    "feedback": "OUTPUT",
    "gains": {
      "kp": {"diag": [1, 1, 1]},
      "kd": {"diag": [1, 1, 1]},
      "l1": {"diag": [1, 1, 1]},
      "l2": {"diag": [1, 1, 1]}
    }
  }
}
)";

TEST(JsonTest, MatchesTheMinimalTextScenario) {
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(
      load_scenario_file(WriteFile("minimal.pbtxt", kMinimal)),
      load_scenario_file(WriteFile("minimal.json", kJson))));
}

TEST(JsonTest, ValidationErrorsHaveLines) {
  const std::string file =
      WriteFile("range.json", Replace(kJson, "\"distance_m\": 1", "\"distance_m\": -1"));
  const ConfigError e = ExpectError([&] { load_scenario_file(file); });
  EXPECT_EQ(e.line(), 14);
  EXPECT_EQ(e.field_path(), "reference.distance_m");
  EXPECT_TRUE(Contains(e.what(), file + ":14: reference.distance_m: value -1"));

  const std::string missing = WriteFile("missing.json", Replace(kJson, "\"north_m\": 0, ", ""));
  const ConfigError m = ExpectError([&] { load_scenario_file(missing); });
  EXPECT_EQ(m.field_path(), "leader.initial_pose.north_m");
  EXPECT_EQ(m.line(), 7);  // The camelCase key "initialPose".
}

TEST(JsonTest, UnknownFieldHasLineAndColumn) {
  const std::string file =
      WriteFile("unknown.json", Replace(kJson, "\"bearing_rad\"", "\"bearing_deg\""));
  const ConfigError e = ExpectError([&] { load_scenario_file(file); });
  EXPECT_EQ(e.line(), 15);
  EXPECT_TRUE(Contains(e.what(), file + ":15:5: unknown field \"bearing_deg\""));
}

TEST(JsonTest, SyntaxErrorHasLine) {
  const std::string file =
      WriteFile("syntax.json", Replace(kJson, "\"distance_m\": 1,", "\"distance_m\" 1,"));
  const ConfigError e = ExpectError([&] { load_scenario_file(file); });
  EXPECT_EQ(e.line(), 14);
  EXPECT_TRUE(Contains(e.what(), "expected ':'"));
}

TEST(JsonTest, BadValueIsReported) {
  const std::string file = WriteFile("enum.json", Replace(kJson, "\"OUTPUT\"", "\"SOMETIMES\""));
  const ConfigError e = ExpectError([&] { load_scenario_file(file); });
  EXPECT_EQ(e.field_path(), "coordination.feedback");
  EXPECT_EQ(e.line(), 19);
  EXPECT_TRUE(Contains(e.what(), "SOMETIMES"));
}

// ---------------------------------------------------------------------------------------------
// Helpers.

TEST(GainMatrixTest, DiagAndFullRowMajor) {
  Gain3 diag;
  for (double v : {1.0, 2.0, 3.0}) diag.add_diag(v);
  EXPECT_EQ(gain_matrix(diag), Eigen::Vector3d(1, 2, 3).asDiagonal().toDenseMatrix());

  Gain3 full;
  for (double v : {1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0}) full.add_full(v);
  const Eigen::Matrix3d k = gain_matrix(full);
  EXPECT_EQ(k(0, 1), 2);
  EXPECT_EQ(k(1, 0), 4);
  EXPECT_EQ(k(2, 2), 9);

  EXPECT_THROW(gain_matrix(Gain3()), ConfigError);
}

TEST(DescribeSchemaTest, ListsPathsUnitsRangesAndDefaults) {
  const std::string schema = describe_schema();
  EXPECT_TRUE(Contains(schema, "reference.distance_m"));
  EXPECT_TRUE(Contains(schema, "[0, 10000] m"));
  EXPECT_TRUE(Contains(schema, "leader.plan[].sine.speed_m_s"));
  EXPECT_TRUE(Contains(schema, "coordination.gains.kp.diag"));
  EXPECT_TRUE(Contains(schema, "CYBERSHIP_II | CYBERSHIP_III"));
  const auto line_of = [&](const std::string& path) {
    const auto start = schema.find("  " + path + " ");
    EXPECT_NE(start, std::string::npos) << path;
    return schema.substr(start, schema.find('\n', start) - start);
  };
  EXPECT_TRUE(Contains(line_of("duration_s"), "required"));
  EXPECT_TRUE(Contains(line_of("environment.bias.noise_clip_sigmas"), "default 3"));
  EXPECT_TRUE(Contains(line_of("follower.thrust_limits.enabled"), "default false"));
}

// ---------------------------------------------------------------------------------------------
// The full-scale fields (issue 7, item 3): froude_scale, gains_froude_scale, link.ais.

TEST(FroudeFieldsTest, DefaultToTheModelAsIdentified) {
  const Scenario s = load_builtin_scenario("t5.1");
  EXPECT_EQ(s.leader().froude_scale(), 1);
  EXPECT_EQ(s.follower().froude_scale(), 1);
  EXPECT_EQ(s.follower().froude_density_ratio(), 1);
  EXPECT_FALSE(s.follower().model_thrust_limits());
  EXPECT_EQ(s.coordination().gains_froude_scale(), 1);
  // An absent link.ais is not created by the defaults (its presence selects AIS reporting).
  EXPECT_FALSE(load_builtin_scenario("t5.1", {"link.report_period_s=0.1"}).link().has_ais());
}

TEST(FroudeFieldsTest, ScaleBelowOneIsRejectedNamingTheField) {
  for (const char* field :
       {"leader.froude_scale", "follower.froude_scale", "coordination.gains_froude_scale"}) {
    const ConfigError e =
        ExpectError([&] { load_builtin_scenario("ais.oc", {std::string(field) + "=0.5"}); });
    EXPECT_EQ(e.field_path(), field) << e.what();
    EXPECT_TRUE(Contains(e.what(), "0.5")) << field;
  }
  const ConfigError big =
      ExpectError([] { load_builtin_scenario("ais.oc", {"follower.froude_scale=5000"}); });
  EXPECT_EQ(big.field_path(), "follower.froude_scale");
  const ConfigError rho =
      ExpectError([] { load_builtin_scenario("ais.oc", {"follower.froude_density_ratio=2"}); });
  EXPECT_EQ(rho.field_path(), "follower.froude_density_ratio");
}

TEST(FroudeFieldsTest, UnknownFieldInTheAisBlockIsNamed) {
  const std::string text = Replace(builtin_scenario_text("ais.oc"), "time_stamp: UTC_SECOND }",
                                   "time_stamp: UTC_SECOND report_interval_s: 3 }");
  const ConfigError e = ExpectError([&] { load_scenario(WriteFile("ais_bad.pbtxt", text)); });
  EXPECT_TRUE(Contains(e.what(), "report_interval_s"));
  EXPECT_GT(e.line(), 0);
}

TEST(FroudeFieldsTest, AisFieldsAreRangeChecked) {
  const ConfigError rate = ExpectError(
      [] { load_builtin_scenario("ais.oc", {"link.ais.changing_course_rate_rad_s=0"}); });
  EXPECT_EQ(rate.field_path(), "link.ais.changing_course_rate_rad_s");
  const ConfigError lat =
      ExpectError([] { load_builtin_scenario("ais.oc", {"link.ais.origin_latitude_deg=91"}); });
  EXPECT_EQ(lat.field_path(), "link.ais.origin_latitude_deg");
  const ConfigError period =
      ExpectError([] { load_builtin_scenario("ais.oc", {"link.ais.report_period_s=-1"}); });
  EXPECT_EQ(period.field_path(), "link.ais.report_period_s");
  // Valid overrides load.
  const Scenario s = load_builtin_scenario(
      "ais.oc", {"link.ais.class_a_intervals=false", "link.ais.report_period_s=2",
                 "link.ais.quantize=false", "link.ais.time_stamp=arrival"});
  EXPECT_FALSE(s.link().ais().class_a_intervals());
  EXPECT_EQ(s.link().ais().report_period_s(), 2);
  EXPECT_EQ(s.link().ais().time_stamp(), ARRIVAL);
}

}  // namespace
}  // namespace alongside::config
