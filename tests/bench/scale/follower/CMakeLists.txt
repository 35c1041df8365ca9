# The follower at scale (issue 10, docs/scale.md): the real alongside-follower with K = 1, 10,
# 100 and 500 coordination pairs at 50 Hz control (--pairs FILE; K = 1 also as the single-pair
# follower), insecure; the bench process plays the K leaders (PositionReport 10 Hz) and the K
# vessels (OwnShipState 50 Hz, on station) on one DDS participant and counts the commands.
# Prints follower CPU per pair, RSS, the achieved command rates and the growth with K; target
# 100 pairs at 50 Hz within one core.
add_executable(alongside_follower_scale_bench follower_scale_bench.cc)
target_include_directories(alongside_follower_scale_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(alongside_follower_scale_bench PRIVATE
  alongside::dds alongside::dds_runtime alongside::scaled_clock alongside::service_ship
  alongside::service_common alongside::ais spdlog::spdlog CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(alongside_follower_scale_bench PRIVATE
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
# Not add_dependencies(... alongside-follower): the bench builds without relinking the follower
# (the custom target below and the smoke's use of the build tree's follower need it built).
alongside_target_options(alongside_follower_scale_bench)

# Smoke (K = 1, 2 s warm-up, 4 s window): the follower commands the bench's vessel at the
# control rate and the figures are finite; asserts nothing about the target.
add_test(NAME follower_scale_bench_smoke COMMAND alongside_follower_scale_bench --smoke)
set_tests_properties(follower_scale_bench_smoke PROPERTIES
  LABELS bench RUN_SERIAL TRUE TIMEOUT 180 RESOURCE_LOCK alongside_whole_fleet)

# The full table (K = 1, 10, 100, 500; 10 s warm-up and 30 s window each, about 4 minutes);
# exits 2 when 100 pairs do not fit in one core.
add_custom_target(follower_scale_bench
  COMMAND alongside_follower_scale_bench --check
          --json-out ${CMAKE_CURRENT_BINARY_DIR}/follower_scale_bench.json
  DEPENDS alongside_follower_scale_bench alongside-follower
  USES_TERMINAL
  COMMENT "The follower at scale: K = 1, 10, 100 and 500 pairs at 50 Hz control, 30 s windows")
