alongside_add_gtest(sim_test
  SOURCES simulation_test.cc output_test.cc link_model_test.cc
  LIBS alongside::sim nlohmann_json::nlohmann_json
  LABELS unit)
