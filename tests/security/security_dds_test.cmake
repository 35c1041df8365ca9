# DDS Security with real participants and the real fleet processes (security_dds_test.cc): no
# certificate, no permission (incl. forged permissions), bad files refused at start, the secured
# default UNREP deployment. Each test makes its own PKIs with deploy/security/make-pki.sh.
alongside_add_gtest(security_dds_test
  SOURCES security_dds_test.cc
  LIBS alongside::ais alongside::dds alongside::dds_runtime alongside::dds_types
    alongside::scaled_clock
  LABELS integration
  SECURE
  RUN_SERIAL)
target_compile_definitions(security_dds_test PRIVATE ${_security_defs}
  ALONGSIDE_LEADER_BIN="$<TARGET_FILE:alongside-leader>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_FLEET_BIN="$<TARGET_FILE:alongside-fleet>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
# alongside-fleet starts the deployment's recorder and monitor from the build tree too.
add_dependencies(security_dds_test alongside-leader alongside-vessel alongside-follower
  alongside-fleet alongside-record alongside-monitor)
