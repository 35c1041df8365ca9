# alongside-traffic's tests, kept with the service; added from tests/browser/CMakeLists.txt
# (tests/ defines alongside_add_gtest and enables testing; services/ is configured before it).

# The traffic model without DDS: tracks, identities, AIS fields, determinism, bad options.
alongside_add_gtest(traffic_core_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/traffic_core_test.cc
  LIBS alongside::traffic_core alongside::ais
  LABELS unit)

# The real process on a test-unique domain, heard by real DDS readers.
alongside_add_gtest(traffic_process_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/traffic_process_test.cc
  LIBS alongside::ais alongside::dds alongside::dds_runtime
  LABELS integration)
target_compile_definitions(traffic_process_test PRIVATE
  ALONGSIDE_TRAFFIC_BIN="$<TARGET_FILE:alongside-traffic>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(traffic_process_test alongside-traffic)
