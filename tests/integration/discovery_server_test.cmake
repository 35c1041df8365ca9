# The fleet through a Fast DDS Discovery Server pair (issue 10, docs/discovery.md): the real
# launcher starting a primary and a backup fast-discovery-server, then the leader, vessel,
# follower and monitor as their clients; the primary SIGKILLed mid-run; and the processes with no
# server to reach, which must not meet. Serial: a whole fleet at time scale 10 on two cores, on
# fixed domain 126 and UDP ports 24126/24127.
find_program(ALONGSIDE_FAST_DISCOVERY_SERVER fast-discovery-server)
if(ALONGSIDE_FAST_DISCOVERY_SERVER)
  alongside_add_gtest(discovery_server_test
    SOURCES discovery_server_test.cc
    LIBS alongside::sim alongside::config nlohmann_json::nlohmann_json
    LABELS integration
    RESOURCE_LOCK alongside_whole_fleet
    RUN_SERIAL)
  target_compile_definitions(discovery_server_test PRIVATE
    ALONGSIDE_FLEET_BIN="$<TARGET_FILE:alongside-fleet>"
    ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
    ALONGSIDE_DEV_PKI_DIR="${ALONGSIDE_DEV_PKI_DIR}")
  add_dependencies(discovery_server_test alongside_dev_pki alongside-fleet alongside-leader
    alongside-vessel alongside-follower alongside-monitor)
else()
  message(STATUS "fast-discovery-server not found (Debian fastdds-tools): no discovery_server_test")
endif()
