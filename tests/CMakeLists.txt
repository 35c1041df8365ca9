find_package(GTest REQUIRED)
include(GoogleTest)

# alongside_add_gtest(<name> SOURCES ... LIBS ... [LABELS label] [RESOURCE_LOCK lock]
# [RUN_SERIAL] [SECURE]): one GoogleTest executable registered with CTest, test by test. Tests sharing a
# RESOURCE_LOCK never run at the same time; a RUN_SERIAL test runs with no other test beside it
# (the whole-fleet tests: four processes at time scale 10 on two cores, where a unit test
# binary on the other core delayed a report or command enough to double the formation's peak
# error). One label: a list would be split by gtest_discover_tests' PROPERTIES.
function(alongside_add_gtest name)
  cmake_parse_arguments(ARG "RUN_SERIAL;SECURE" "RESOURCE_LOCK" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  alongside_target_options(${name})
  # DDS Security (issue 9) is on by default in every fleet process; the tests that are not about
  # security run the processes they start insecure, explicitly, through ALONGSIDE_INSECURE=1
  # (docs/security.md). SECURE tests make their own PKIs and get no such variable.
  set(props LABELS "${ARG_LABELS}")
  if(NOT ARG_SECURE)
    list(APPEND props ENVIRONMENT "ALONGSIDE_INSECURE=1")
  endif()
  if(ARG_RESOURCE_LOCK)
    list(APPEND props RESOURCE_LOCK ${ARG_RESOURCE_LOCK})
  endif()
  if(ARG_RUN_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

add_subdirectory(unit)
add_subdirectory(scenario)
add_subdirectory(integration)
add_subdirectory(fault)
add_subdirectory(browser)
# DDS Security with real participants (issue 9, docs/security.md).
add_subdirectory(security)
# Independent readers of what Alongside writes (issue 8: MCAP with @mcap/core in Node).
add_subdirectory(interop)
# record_replay_test runs tests/interop's Node checker on a recorded fleet log.
if(TARGET alongside_mcap_interop_node)
  add_dependencies(record_replay_test alongside_mcap_interop_node)
endif()
# alongside-ais's tests (issue 7), kept with the service in services/ais/test.
add_subdirectory(${PROJECT_SOURCE_DIR}/services/ais/test ${CMAKE_CURRENT_BINARY_DIR}/ais_gateway)
if(ALONGSIDE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The console page's unit conversions and geodesy (services/monitor/web/units.js), in Node:
# 'not available' as n/a, knots, compass bearings, lat/lon <-> local NED against GeographicLib.
find_program(ALONGSIDE_NODE node)
if(ALONGSIDE_NODE)
  add_test(NAME ConsoleUnits
           COMMAND ${ALONGSIDE_NODE} --test
                   ${PROJECT_SOURCE_DIR}/services/monitor/web/test/units.test.mjs)
  set_tests_properties(ConsoleUnits PROPERTIES LABELS unit TIMEOUT 60)
endif()
