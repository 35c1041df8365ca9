# Whole-process tests: the real binaries, bounded runs, deadlines.
alongside_add_gtest(sim_cli_test
  SOURCES sim_cli_test.cc
  LIBS nlohmann_json::nlohmann_json
  LABELS integration)
target_compile_definitions(sim_cli_test PRIVATE ALONGSIDE_SIM_BIN="$<TARGET_FILE:alongside-sim>")
add_dependencies(sim_cli_test alongside-sim)

# alongside-leader: the real process on a test-unique domain, heard by a real DDS reader.
alongside_add_gtest(leader_process_test
  SOURCES leader_process_test.cc
  LIBS alongside::sim alongside::config alongside::ais alongside::dds alongside::dds_runtime
  LABELS integration)
target_compile_definitions(leader_process_test PRIVATE
  ALONGSIDE_LEADER_BIN="$<TARGET_FILE:alongside-leader>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(leader_process_test alongside-leader)

# alongside-vessel: the real process on a test-unique domain, driven by a real ThrustCommand
# writer and heard by a real OwnShipState reader.
alongside_add_gtest(vessel_process_test
  SOURCES vessel_process_test.cc
  LIBS alongside::config alongside::ais alongside::dds alongside::dds_runtime
    alongside::scaled_clock
  LABELS integration)
target_compile_definitions(vessel_process_test PRIVATE
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(vessel_process_test alongside-vessel)

# alongside-follower: the real process on a test-unique domain; the test plays the leader and
# the vessel with real DDS writers and hears ThrustCommand / CoordinationStatus.
alongside_add_gtest(follower_process_test
  SOURCES follower_process_test.cc
  LIBS alongside::config alongside::ais alongside::dds alongside::dds_runtime
    alongside::scaled_clock
  LABELS integration)
target_compile_definitions(follower_process_test PRIVATE
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(follower_process_test alongside-follower alongside-vessel)

# alongside-fleet: the real launcher starting the real leader, vessel and follower (found in
# the build tree next to it) from a deployment file the test writes, on a test-unique domain.
alongside_add_gtest(fleet_process_test
  SOURCES fleet_process_test.cc
  LABELS integration)
target_compile_definitions(fleet_process_test PRIVATE
  ALONGSIDE_FLEET_BIN="$<TARGET_FILE:alongside-fleet>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
  ALONGSIDE_DEV_PKI_DIR="${ALONGSIDE_DEV_PKI_DIR}")
add_dependencies(fleet_process_test alongside_dev_pki alongside-fleet alongside-leader alongside-vessel
  alongside-follower alongside-record)

# alongside-monitor: the real process on a test-unique domain; the test plays the leader, the
# vessel and two followers with real DDS writers and reads the JSON Lines status stream.
alongside_add_gtest(monitor_process_test
  SOURCES monitor_process_test.cc
  LIBS alongside::config alongside::ais alongside::dds alongside::dds_runtime
    alongside::scaled_clock nlohmann_json::nlohmann_json
  LABELS integration)
target_compile_definitions(monitor_process_test PRIVATE
  ALONGSIDE_MONITOR_BIN="$<TARGET_FILE:alongside-monitor>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(monitor_process_test alongside-monitor)

# The whole fleet: the four real processes on one domain and clock at time scale 10 for 300
# scenario s, judged from the monitor's stream against the in-process simulator.
alongside_add_gtest(unrep_fleet_test
  SOURCES unrep_fleet_test.cc
  LIBS alongside::sim alongside::config nlohmann_json::nlohmann_json
  LABELS integration
  RESOURCE_LOCK alongside_whole_fleet
  RUN_SERIAL)
target_compile_definitions(unrep_fleet_test PRIVATE
  ALONGSIDE_LEADER_BIN="$<TARGET_FILE:alongside-leader>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_MONITOR_BIN="$<TARGET_FILE:alongside-monitor>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(unrep_fleet_test alongside-leader alongside-vessel alongside-follower
  alongside-monitor)

# The in-process fault transport (issue 5): two participants in one process on a claimed
# test domain, one with a fault profile written by the test (loss, bursts, blackout,
# duplicates, reordering, delay, discovery untouched, profile selection, bad profiles).
alongside_add_gtest(fault_transport_test
  SOURCES fault_transport_test.cc
  LIBS alongside::dds_runtime alongside::dds_fault
  LABELS integration)
target_compile_definitions(fault_transport_test PRIVATE
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")

# alongside-monitor's console server (issue 6): the real process on a test-unique domain with an
# ephemeral HTTP port; cpp-httplib clients, raw sockets (a console that stops reading) and a
# real DDS reader of the StationSetpoints its operator commands publish.
alongside_add_gtest(monitor_web_test
  SOURCES monitor_web_test.cc
  LIBS alongside::ais alongside::dds alongside::dds_runtime nlohmann_json::nlohmann_json
    PkgConfig::CPP_HTTPLIB
  LABELS integration)
target_compile_definitions(monitor_web_test PRIVATE
  ALONGSIDE_MONITOR_BIN="$<TARGET_FILE:alongside-monitor>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(monitor_web_test alongside-monitor)

find_program(ALONGSIDE_NODE node)
# alongside-record and alongside-replay (issue 8): a deployment run recorded under
# alongside-fleet, replayed and recorded again, a recorder killed mid-write, the follower's
# offline re-run on the log, and bad logs. Serial: the kill case measures a recorder under load.
alongside_add_gtest(record_replay_test
  SOURCES record_replay_test.cc
  LIBS alongside::record alongside::mcap nlohmann_json::nlohmann_json
  LABELS integration
  RESOURCE_LOCK alongside_whole_fleet
  RUN_SERIAL)
target_compile_definitions(record_replay_test PRIVATE
  ALONGSIDE_FLEET_BIN="$<TARGET_FILE:alongside-fleet>"
  ALONGSIDE_RECORD_BIN="$<TARGET_FILE:alongside-record>"
  ALONGSIDE_REPLAY_BIN="$<TARGET_FILE:alongside-replay>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_NODE="${ALONGSIDE_NODE}"
  # tests/interop/mcap installs it (npm ci of @mcap/core, protobufjs, fzstd) into the build tree.
  ALONGSIDE_CHECK_MCAP_SCRIPT="${CMAKE_BINARY_DIR}/tests/interop/mcap/npm/check_mcap.mjs"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(record_replay_test alongside-fleet alongside-leader alongside-vessel
  alongside-follower alongside-record alongside-replay)
# (tests/CMakeLists.txt adds the dependency on the Node packages once tests/interop exists.)

# Discovery at scale (issue 10, docs/discovery.md): the fleet through a Discovery Server pair.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/discovery_server_test.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/discovery_server_test.cmake)
endif()

# alongside-follower --pairs (issue 10): one real follower running three pairs (a shared leader
# with a minimum separation, a convoy) and three real vessels; the test plays the leader.
alongside_add_gtest(follower_pairs_test
  SOURCES follower_pairs_test.cc
  LIBS alongside::config alongside::ais alongside::dds alongside::dds_runtime
    alongside::scaled_clock
  LABELS integration
  RESOURCE_LOCK alongside_whole_fleet)
target_compile_definitions(follower_pairs_test PRIVATE
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(follower_pairs_test alongside-follower alongside-vessel)
# The multi-host test (issue 10: network namespaces as hosts, root).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.cc)
  include(${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.cmake OPTIONAL)
endif()
