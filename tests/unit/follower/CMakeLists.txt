# alongside::follower_core (services/follower): sample acceptance, measurement assembly,
# leader-frame errors, command and status builders.
alongside_add_gtest(follower_core_test
  SOURCES follower_core_test.cc
  LIBS alongside::follower_core alongside::config
  LABELS unit)

# follower::Coordinator and follower::rerun (issue 8, alongside-follower --rerun): a closed-loop
# "live" follower captured as a record::Voyage and re-run offline.
alongside_add_gtest(follower_rerun_test
  SOURCES rerun_test.cc
  LIBS alongside::follower_rerun alongside::follower_core alongside::config nlohmann_json::nlohmann_json
  LABELS unit)

# alongside-follower --rerun on an MCAP log written with common/mcap and common/record's codecs
# and read back with record::read_voyage; also runs the binary.
if(TARGET alongside_record AND TARGET alongside_mcap)
  alongside_add_gtest(follower_rerun_log_test
    SOURCES rerun_log_test.cc
    LIBS alongside::follower_rerun alongside::follower_core alongside::config alongside_record
         alongside_mcap alongside::dds nlohmann_json::nlohmann_json
    LABELS unit)
  target_compile_definitions(follower_rerun_log_test PRIVATE
    ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>")
  add_dependencies(follower_rerun_log_test alongside-follower)
endif()

# alongside-follower --pairs (issue 10): the pairs file, the checks between pairs of one leader
# and the station guard.
alongside_add_gtest(follower_pairs_file_test
  SOURCES pairs_test.cc
  LIBS alongside::follower_pairs alongside::follower_core alongside::config
  LABELS unit)
target_compile_definitions(follower_pairs_file_test PRIVATE
  ALONGSIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
