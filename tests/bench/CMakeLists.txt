# Speed targets live here, not in timed unit tests (issue 2: < 1 us per controller step,
# > 5,000x real time for a whole T5.1 run without CSV output).
find_package(benchmark REQUIRED)
add_executable(alongside_bench coordination_bench.cc)
target_link_libraries(alongside_bench PRIVATE alongside::sim alongside::config benchmark::benchmark)
alongside_target_options(alongside_bench)
# Smoke run so the benchmarks cannot rot; it asserts nothing about speed.
add_test(NAME bench_smoke COMMAND alongside_bench --benchmark_min_time=0.01)
set_tests_properties(bench_smoke PROPERTIES LABELS bench)

# The monitor core under AIS traffic (issue 6: 1,000 vessels at 1 Hz; issue 10: 10,000): samples,
# snapshots with the fleet and the CPA search, the console's JSON (docs/monitor.md).
add_executable(alongside_monitor_bench monitor_core_bench.cc)
target_link_libraries(alongside_monitor_bench PRIVATE alongside::monitor_core
                      nlohmann_json::nlohmann_json benchmark::benchmark)
alongside_target_options(alongside_monitor_bench)
add_test(NAME monitor_core_bench_smoke COMMAND alongside_monitor_bench --benchmark_min_time=0.01
         --benchmark_filter=-BM_CpaBruteForce/10000)
set_tests_properties(monitor_core_bench_smoke PROPERTIES LABELS bench)

# The AIVDM codec (issue 7: decode >= 200,000 sentences/s on one core; docs/nmea.md).
add_executable(alongside_nmea_bench nmea_bench.cc)
target_link_libraries(alongside_nmea_bench PRIVATE alongside::nmea benchmark::benchmark)
alongside_target_options(alongside_nmea_bench)
add_test(NAME nmea_bench_smoke COMMAND alongside_nmea_bench --benchmark_min_time=0.01)
set_tests_properties(nmea_bench_smoke PROPERTIES LABELS bench)

# The latency benchmark (issue 4, docs/latency.md): pipeline vs bare Fast DDS ping-pong.
add_subdirectory(latency)

# The console under load (issue 6, docs/console.md "Browser tests and load"): the deployment,
# alongside-traffic with 1,000 vessels at 1 Hz and the console in headless chromium
# (console_load.mjs prints the table). The CTest run is an 8 s smoke: it checks that the
# measurement runs and its figures are finite, not the targets; the full 30 s measurement,
# which exits 2 on a missed target: `cmake --build build --target console_load`.
if(ALONGSIDE_NODE_EXECUTABLE AND DEFINED ALONGSIDE_BROWSER_ENV)
  add_test(NAME console_load_smoke
    COMMAND ${ALONGSIDE_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/console_load.mjs
            --smoke --window-s 8 --warmup-s 2)
  set_tests_properties(console_load_smoke PROPERTIES
    LABELS bench RUN_SERIAL TRUE RESOURCE_LOCK alongside_whole_fleet TIMEOUT 240
    SKIP_RETURN_CODE 77 ENVIRONMENT "${ALONGSIDE_BROWSER_ENV}")
  add_custom_target(console_load
    COMMAND ${CMAKE_COMMAND} -E env ${ALONGSIDE_BROWSER_ENV}
            ${ALONGSIDE_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/console_load.mjs
            --json-out ${CMAKE_CURRENT_BINARY_DIR}/console_load.json
    DEPENDS alongside_browser_tests
    USES_TERMINAL
    COMMENT "The console under load: 1,000 AIS vessels at 1 Hz, 30 s window")
endif()

# The recorder under load (issue 8: 20,000 samples/s on one core with no loss;
# docs/recording.md): the real alongside-record pinned to one core, this process publishing.
# The CTest run is a 2 s smoke at 2,000 samples/s; the measurement: run alongside_record_bench.
add_executable(alongside_record_bench record_bench.cc)
target_link_libraries(alongside_record_bench PRIVATE alongside::dds alongside::dds_runtime
                      alongside::record)
target_include_directories(alongside_record_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(alongside_record_bench PRIVATE
  ALONGSIDE_RECORD_BIN="$<TARGET_FILE:alongside-record>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(alongside_record_bench alongside-record)
alongside_target_options(alongside_record_bench)
add_test(NAME record_bench_smoke COMMAND alongside_record_bench --smoke)
set_tests_properties(record_bench_smoke PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 120
  ENVIRONMENT "ALONGSIDE_INSECURE=1")
add_subdirectory(scale)
