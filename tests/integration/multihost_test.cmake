# The fleet on five hosts (issue 10, docs/hosts.md): deploy/fleets/unrep_hosts.pbtxt run by the
# real launcher with leader, vessel, follower and monitor each in a network namespace of its own
# and the Discovery Server pair in a fifth (deploy/hosts/netns.sh), over UDP only; the primary
# server SIGKILLed mid-run. Needs root (the test fails saying so, or skips with
# ALONGSIDE_SKIP_NETNS=1). Serial: a whole fleet at time scale 10 on two cores.
find_program(ALONGSIDE_FAST_DISCOVERY_SERVER fast-discovery-server)
if(ALONGSIDE_FAST_DISCOVERY_SERVER)
  alongside_add_gtest(multihost_test
    SOURCES multihost_test.cc
    LABELS integration
    RESOURCE_LOCK alongside_whole_fleet
    RUN_SERIAL)
  target_compile_definitions(multihost_test PRIVATE
    ALONGSIDE_FLEET_BIN="$<TARGET_FILE:alongside-fleet>"
    ALONGSIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(multihost_test alongside-fleet alongside-leader alongside-vessel
    alongside-follower alongside-monitor)
else()
  message(STATUS "fast-discovery-server not found (Debian fastdds-tools): no multihost_test")
endif()

