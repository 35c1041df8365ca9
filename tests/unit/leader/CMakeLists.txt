# alongside::leader_core (services/leader): the leader twin against the simulator's leader, and
# the AIS fix of its state.
alongside_add_gtest(leader_core_test
  SOURCES leader_core_test.cc
  LIBS alongside::leader_core alongside::config
  LABELS unit)
