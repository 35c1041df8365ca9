# Closed-loop scenario tests: the thesis scenarios run through the simulator, asserting error
# bounds after settling, rate independence and robustness (coordination.md sec. 8-9).
alongside_add_gtest(scenario_test
  SOURCES thesis_scenarios_test.cc robustness_test.cc virtual_vehicle_test.cc manipulator_test.cc
  LIBS alongside::sim alongside::config
  LABELS scenario)

# The fleet's data path in one process (leader, vessel and follower cores on sampled AIS
# messages) against the simulator.
alongside_add_gtest(fleet_twin_test
  SOURCES fleet_twin_test.cc
  LIBS alongside::leader_core alongside::vessel_core alongside::follower_core alongside::config
  LABELS scenario)

# The simulator's link model (report period, loss, delay, blackouts) against the fleet twin,
# and what losses and blackouts cost (issue 5).
alongside_add_gtest(link_twin_test
  SOURCES link_twin_test.cc
  LIBS alongside::leader_core alongside::vessel_core alongside::follower_core alongside::config
  LABELS scenario)

# AIS-rate coordination at full scale (issue 7, item 3; docs/ais_rate.md): the Froude-scaled
# UNREP scenarios ais.* behind AIS class A reporting against the 10 Hz exact link.
alongside_add_gtest(ais_rate_test
  SOURCES ais_rate_test.cc
  LIBS alongside::sim alongside::config
  LABELS scenario)
