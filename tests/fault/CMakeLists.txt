# Network-level fault harness (issue 5): the four real processes, each on a network namespace
# "host" of its own, with nftables drops, link cuts, freezes, kills and restarts. Needs root
# (the cases skip with the reason otherwise); `ctest -L fault`.
#
# Every test here is also labelled `integration` (the directory's LABELS): a list value in
# gtest_discover_tests' PROPERTIES is split at its ";" and shifts the name/value pairs after it
# (LABELS "fault;integration" left the cases with only `fault` and without their TIMEOUT and
# RESOURCE_LOCK), so each discovery below names one label.
set_property(DIRECTORY PROPERTY LABELS integration)
# The processes run insecure, explicitly (DDS Security is issue 9's tests/security).

add_library(alongside_fault_harness STATIC netns_harness.cc)
target_include_directories(alongside_fault_harness PUBLIC ${PROJECT_SOURCE_DIR})
alongside_target_options(alongside_fault_harness)

add_executable(fault_netns_test fault_netns_test.cc)
target_link_libraries(fault_netns_test PRIVATE alongside_fault_harness alongside::sim
  alongside::config alongside::leader_core nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_include_directories(fault_netns_test PRIVATE ${PROJECT_SOURCE_DIR})
alongside_target_options(fault_netns_test)
target_compile_definitions(fault_netns_test PRIVATE
  ALONGSIDE_LEADER_BIN="$<TARGET_FILE:alongside-leader>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_MONITOR_BIN="$<TARGET_FILE:alongside-monitor>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(fault_netns_test alongside-leader alongside-vessel alongside-follower
  alongside-monitor)
# One case at a time and nothing else beside it (four processes at time scale 10 each; two
# cores), generous timeout.
gtest_discover_tests(fault_netns_test DISCOVERY_TIMEOUT 60 PROPERTIES
  LABELS fault TIMEOUT 240 RESOURCE_LOCK alongside_whole_fleet RUN_SERIAL TRUE
  ENVIRONMENT ALONGSIDE_INSECURE=1)

# Issue 5's fault matrix without root: the four real processes on one test-unique domain, the
# leader's PositionReports faulted by the in-process fault transport (--fault-profile written by
# the test): lossless, Bernoulli 10/30/50 %, 1 s bursts, 300 ms late with jitter, duplicates,
# reordering; each against its bounds, three against the offline twin. `ctest -L fault_matrix`.
add_executable(fault_matrix_test fault_matrix_test.cc)
target_link_libraries(fault_matrix_test PRIVATE alongside::sim alongside::config
  nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_include_directories(fault_matrix_test PRIVATE ${PROJECT_SOURCE_DIR})
alongside_target_options(fault_matrix_test)
target_compile_definitions(fault_matrix_test PRIVATE
  ALONGSIDE_LEADER_BIN="$<TARGET_FILE:alongside-leader>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_MONITOR_BIN="$<TARGET_FILE:alongside-monitor>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(fault_matrix_test alongside-leader alongside-vessel alongside-follower
  alongside-monitor)
# One fleet at a time (four processes at time scale 10 each; two cores). A case runs ~25 wall
# s; the 30 % case also runs the lossless reference (each ctest case is its own process).
gtest_discover_tests(fault_matrix_test DISCOVERY_TIMEOUT 60 PROPERTIES
  LABELS fault_matrix TIMEOUT 180 RESOURCE_LOCK alongside_whole_fleet RUN_SERIAL TRUE
  ENVIRONMENT ALONGSIDE_INSECURE=1)
