# Unit tests for alongside::config (scenario loading, overrides, validation, defaults).
alongside_add_gtest(config_test
  SOURCES scenario_loader_test.cc
  LIBS alongside::config
  LABELS unit)
