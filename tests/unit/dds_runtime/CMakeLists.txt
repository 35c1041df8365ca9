# alongside::dds_runtime over real Fast DDS (two participants in one process, a test-unique
# domain and topic names, so parallel ctest runs do not meet): label integration.
alongside_add_gtest(dds_runtime_test
  SOURCES dds_runtime_test.cc
  LIBS alongside::dds_runtime
  LABELS integration)
target_compile_definitions(dds_runtime_test PRIVATE
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")

# The scaled scenario clock (no DDS): label unit.
alongside_add_gtest(scaled_clock_test
  SOURCES scaled_clock_test.cc
  LIBS alongside::scaled_clock
  LABELS unit)
