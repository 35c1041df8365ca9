# alongside-ais's tests, kept with the service; added from tests/CMakeLists.txt (tests/ defines
# alongside_add_gtest and enables testing; services/ is configured before it).
# The gateway core without sockets or DDS: options, times, routing, merging, rate limit, filter.
alongside_add_gtest(ais_gateway_core_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/gateway_core_test.cc
  LIBS alongside::ais_gateway_core alongside::nmea alongside::ais
  LABELS unit)

# The real process on a test-unique domain: NMEA over UDP / TCP in, DDS out (and back), bad input
# counted per reason, gpsdecode (Debian gpsd-clients) agreeing with what goes out, bad options.
alongside_add_gtest(ais_process_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ais_process_test.cc
  LIBS alongside::nmea alongside::ais alongside::dds alongside::dds_runtime
    nlohmann_json::nlohmann_json
  LABELS integration)
target_compile_definitions(ais_process_test PRIVATE
  ALONGSIDE_AIS_BIN="$<TARGET_FILE:alongside-ais>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(ais_process_test alongside-ais)

# Issue 7's end-to-end test: a leader NMEA file -> alongside-ais -> DDS -> alongside-follower
# (--leader-link ais) + alongside-vessel on the full-scale scenario ais.oc, time scale 10.
alongside_add_gtest(ais_end_to_end_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ais_end_to_end_test.cc
  LIBS alongside::nmea alongside::ais alongside::dds alongside::dds_runtime
    nlohmann_json::nlohmann_json
  LABELS integration
  RESOURCE_LOCK alongside_whole_fleet
  RUN_SERIAL)
target_compile_definitions(ais_end_to_end_test PRIVATE
  ALONGSIDE_AIS_BIN="$<TARGET_FILE:alongside-ais>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(ais_end_to_end_test alongside-ais alongside-vessel alongside-follower)
