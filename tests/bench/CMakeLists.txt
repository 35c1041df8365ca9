# Speed targets live here, not in timed unit tests (issue 2: < 1 us per controller step,
# > 5,000x real time for a whole T5.1 run without CSV output).
find_package(benchmark REQUIRED)
add_executable(alongside_bench coordination_bench.cc)
target_link_libraries(alongside_bench PRIVATE alongside::sim alongside::config benchmark::benchmark)
alongside_target_options(alongside_bench)
# Smoke run so the benchmarks cannot rot; it asserts nothing about speed.
add_test(NAME bench_smoke COMMAND alongside_bench --benchmark_min_time=0.01)
set_tests_properties(bench_smoke PROPERTIES LABELS bench)

# The latency benchmark (issue 4, docs/latency.md): pipeline vs bare Fast DDS ping-pong.
add_subdirectory(latency)
