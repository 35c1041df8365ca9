# The monitor at scale (issue 10, docs/scale.md section 4): the real alongside-monitor (console
# on, no display) with N = 100, 1,000 and 10,000 AIS vessels at 1 Hz from the real
# alongside-traffic, secured with the development PKI by default. Prints monitor CPU, RSS, peak
# RSS, samples received per second and the log-log growth between the N values; targets
# 10,000 vessels within one core and 1 GiB. The bench drives processes only (no DDS of its own).
add_executable(alongside_monitor_scale_bench monitor_scale_bench.cc)
target_include_directories(alongside_monitor_scale_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(alongside_monitor_scale_bench PRIVATE spdlog::spdlog CLI11::CLI11
                                                            nlohmann_json::nlohmann_json)
target_compile_definitions(alongside_monitor_scale_bench PRIVATE
  ALONGSIDE_MONITOR_BIN="$<TARGET_FILE:alongside-monitor>"
  ALONGSIDE_TRAFFIC_BIN="$<TARGET_FILE:alongside-traffic>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
  ALONGSIDE_DEV_PKI_DIR="${ALONGSIDE_DEV_PKI_DIR}")
add_dependencies(alongside_monitor_scale_bench alongside-monitor alongside-traffic
                 alongside_dev_pki)
alongside_target_options(alongside_monitor_scale_bench)

# Smoke (N = 100, 2 s warm-up, 4 s window, secured): the traffic reaches the monitor in the
# default deployment's mode and the figures are finite; asserts nothing about the targets.
add_test(NAME monitor_scale_bench_smoke COMMAND alongside_monitor_scale_bench --smoke)
set_tests_properties(monitor_scale_bench_smoke PROPERTIES
  LABELS bench RUN_SERIAL TRUE TIMEOUT 180 RESOURCE_LOCK alongside_whole_fleet)

# The full table (N = 0 baseline, 100, 1,000, 10,000; 10 s warm-up and 30 s window each, about
# 4 minutes); exits 2 when a target is missed.
add_custom_target(monitor_scale_bench
  COMMAND alongside_monitor_scale_bench --check
          --json-out ${CMAKE_CURRENT_BINARY_DIR}/monitor_scale_bench.json
  DEPENDS alongside_monitor_scale_bench
  USES_TERMINAL
  COMMENT "The monitor at scale: 100, 1,000 and 10,000 AIS vessels at 1 Hz, 30 s windows")
