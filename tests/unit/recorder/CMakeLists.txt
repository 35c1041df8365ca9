# alongside-record's and alongside-replay's cores (services/record, services/replay), no DDS.
alongside_add_gtest(recorder_test
  SOURCES recorder_test.cc
  LIBS alongside::recorder_core alongside::replay_core alongside::record alongside::mcap
  LABELS unit)
