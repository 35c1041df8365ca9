find_package(GTest REQUIRED)
include(GoogleTest)

# alongside_add_gtest(<name> SOURCES ... LIBS ...): one GoogleTest executable registered
# with CTest, test by test.
function(alongside_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  alongside_target_options(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

add_subdirectory(unit)
add_subdirectory(scenario)
add_subdirectory(integration)
if(ALONGSIDE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
