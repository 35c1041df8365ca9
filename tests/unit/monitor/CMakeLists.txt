# alongside::monitor_core (services/monitor): leader pose at a state's time, formation error and
# statistics, per-topic counts, bursts, unexpected MMSIs, second follower, alarms, JSON line.
alongside_add_gtest(monitor_core_test
  SOURCES monitor_core_test.cc
  LIBS alongside::monitor_core nlohmann_json::nlohmann_json
  LABELS unit)
