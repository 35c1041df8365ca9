# Closed-loop scenario tests: the thesis scenarios run through the simulator, asserting error
# bounds after settling, rate independence and robustness (coordination.md sec. 8-9).
alongside_add_gtest(scenario_test
  SOURCES thesis_scenarios_test.cc robustness_test.cc virtual_vehicle_test.cc manipulator_test.cc
  LIBS alongside::sim alongside::config
  LABELS scenario)
