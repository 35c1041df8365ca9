# alongside::vessel_core (services/vessel): command acceptance and staleness, saturation, and the
# vessel twin against the simulator's follower.
alongside_add_gtest(vessel_core_test
  SOURCES vessel_core_test.cc
  LIBS alongside::vessel_core alongside::config
  LABELS unit)
