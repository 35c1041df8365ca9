# alongside::follower_core (services/follower): sample acceptance, measurement assembly,
# leader-frame errors, command and status builders.
alongside_add_gtest(follower_core_test
  SOURCES follower_core_test.cc
  LIBS alongside::follower_core alongside::config
  LABELS unit)
