# Issue 4's latency benchmark (docs/latency.md): leader report -> ThrustCommand at the vessel
# through the real processes, next to a bare Fast DDS ping-pong with the same types and QoS.
# It prints a table; the only assertion is the smoke test's exit code.

# alongside-pingpong: the bare transport baseline (ping / pong roles).
add_executable(alongside-pingpong pingpong.cc)
target_link_libraries(alongside-pingpong PRIVATE alongside::dds_runtime alongside::service_common
                                                 spdlog::spdlog CLI11::CLI11)
target_compile_definitions(alongside-pingpong PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-pingpong)

# alongside_latency_bench: runs the pipeline and the ping-pong and prints the table.
add_executable(alongside_latency_bench latency_bench.cc)
target_include_directories(alongside_latency_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(alongside_latency_bench PRIVATE alongside::dds_runtime fastrtps
                                                      spdlog::spdlog CLI11::CLI11)
target_compile_definitions(alongside_latency_bench PRIVATE
  ALONGSIDE_LEADER_BIN="$<TARGET_FILE:alongside-leader>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_PINGPONG_BIN="$<TARGET_FILE:alongside-pingpong>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
  # The secured runs' PKI (issue 9): made per run in the run directory.
  ALONGSIDE_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
add_dependencies(alongside_latency_bench alongside-leader alongside-follower alongside-vessel
  alongside-pingpong)
alongside_target_options(alongside_latency_bench)

# Nearest-rank percentiles of the table.
alongside_add_gtest(percentile_test
  SOURCES percentile_test.cc
  LABELS unit)

# Smoke run (about 3 s of samples per figure and security mode + the PKI + start-up): runs
# unsecured and secured (--security both, the default) and prints the table (the driver exits 0
# only after printing it); asserts nothing about the latencies. The driver passes --insecure or
# --security-dir to every child itself.
add_test(NAME latency_bench_smoke
  COMMAND alongside_latency_bench --samples 200 --time-scale 1 --report-rate-hz 100 --rounds 1)
set_tests_properties(latency_bench_smoke PROPERTIES LABELS bench TIMEOUT 120)
