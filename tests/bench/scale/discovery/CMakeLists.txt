# Discovery at scale (issue 10 part 2, docs/scale.md): time until P participants have all
# discovered each other, simple discovery against a primary + backup Fast DDS Discovery Server
# (`fastdds discovery`, Debian fastdds-tools), for P = 10, 30, 60.

# alongside-discovery-probe: one process = one participant with a writer and a reader on the
# probe topic; prints "matched_all ..." once both have matched every other probe.
add_executable(alongside-discovery-probe discovery_probe.cc)
target_include_directories(alongside-discovery-probe PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(alongside-discovery-probe PRIVATE alongside::dds_runtime
                      alongside::service_common spdlog::spdlog CLI11::CLI11)
target_compile_definitions(alongside-discovery-probe PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-discovery-probe)

# alongside_discovery_bench: starts the probes (and the servers), prints the table.
find_program(ALONGSIDE_FASTDDS_EXECUTABLE fastdds)
if(NOT ALONGSIDE_FASTDDS_EXECUTABLE)
  set(ALONGSIDE_FASTDDS_EXECUTABLE "")
endif()
add_executable(alongside_discovery_bench discovery_bench.cc)
target_link_libraries(alongside_discovery_bench PRIVATE spdlog::spdlog CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_compile_definitions(alongside_discovery_bench PRIVATE
  ALONGSIDE_DISCOVERY_PROBE_BIN="$<TARGET_FILE:alongside-discovery-probe>"
  ALONGSIDE_FASTDDS_BIN="${ALONGSIDE_FASTDDS_EXECUTABLE}"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
  ALONGSIDE_DISCOVERY_COUNT_PROFILE="${CMAKE_CURRENT_SOURCE_DIR}/count_only.pbtxt")
add_dependencies(alongside_discovery_bench alongside-discovery-probe)
alongside_target_options(alongside_discovery_bench)

# Smoke: P = 10, both modes, one round, the 3 s control run (no server: nothing may match).
# Asserts only that every probe matched in every round and the control stayed unmatched.
# Exit 77 (skipped): no fastdds executable.
add_test(NAME discovery_bench_smoke
  COMMAND alongside_discovery_bench --smoke
          --json-out ${CMAKE_CURRENT_BINARY_DIR}/discovery_bench_smoke.json)
set_tests_properties(discovery_bench_smoke PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 240
  SKIP_RETURN_CODE 77 ENVIRONMENT "ALONGSIDE_INSECURE=1")

# The full table: P = 10, 30, 60, both modes, 3 rounds, then the same with datagram counts.
add_custom_target(discovery_bench
  COMMAND alongside_discovery_bench
          --json-out ${CMAKE_CURRENT_BINARY_DIR}/discovery_bench.json
  COMMAND alongside_discovery_bench --count-datagrams --rounds 1 --control-s 0
          --json-out ${CMAKE_CURRENT_BINARY_DIR}/discovery_bench_datagrams.json
  DEPENDS alongside_discovery_bench alongside-discovery-probe
  USES_TERMINAL
  COMMENT "Discovery time for P = 10, 30, 60 participants, simple vs Discovery Server")
