# alongside::mcap (issue 8): format, truncation, corruption, crash, disk-full, rotation tests.
alongside_add_gtest(mcap_test
  SOURCES mcap_test.cc
  LIBS alongside::mcap
  LABELS unit)
