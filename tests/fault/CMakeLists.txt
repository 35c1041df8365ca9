# Network-level fault harness (issue 5): the four real processes, each on a network namespace
# "host" of its own, with nftables drops, link cuts, freezes, kills and restarts. Needs root
# (the cases skip with the reason otherwise); `ctest -L fault`.
add_library(alongside_fault_harness STATIC netns_harness.cc)
target_include_directories(alongside_fault_harness PUBLIC ${PROJECT_SOURCE_DIR})
alongside_target_options(alongside_fault_harness)

add_executable(fault_netns_test fault_netns_test.cc)
target_link_libraries(fault_netns_test PRIVATE alongside_fault_harness alongside::sim
  alongside::config nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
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
# One case at a time (four processes at time scale 10 each; two cores), generous timeout.
gtest_discover_tests(fault_netns_test DISCOVERY_TIMEOUT 60 PROPERTIES
  LABELS "fault;integration" TIMEOUT 240 RESOURCE_LOCK alongside_whole_fleet)
