# Whole-process tests: the real binaries, bounded runs, deadlines.
alongside_add_gtest(sim_cli_test
  SOURCES sim_cli_test.cc
  LIBS nlohmann_json::nlohmann_json
  LABELS integration)
target_compile_definitions(sim_cli_test PRIVATE ALONGSIDE_SIM_BIN="$<TARGET_FILE:alongside-sim>")
add_dependencies(sim_cli_test alongside-sim)
