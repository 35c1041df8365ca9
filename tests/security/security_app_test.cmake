# Application-level security with real, secured processes (issue 9): a replay of recorded
# leader reports with the leader's own (stolen) identity is rejected by the follower's order
# checks; an identity without the leader's permission cannot even start the replay's writer; a
# spoofed leader report 50 m off the track is rejected as an outlier and alarmed by the monitor,
# and the vessel does not move toward it. Each suite makes its own PKI (make-pki.sh dev-fleet).
alongside_add_gtest(security_app_test
  SOURCES security_app_test.cc
  LIBS alongside::ais alongside::dds alongside::dds_runtime alongside::scaled_clock
    alongside::record nlohmann_json::nlohmann_json
  LABELS integration
  SECURE
  RUN_SERIAL)
target_compile_definitions(security_app_test PRIVATE ${_security_defs}
  ALONGSIDE_LEADER_BIN="$<TARGET_FILE:alongside-leader>"
  ALONGSIDE_VESSEL_BIN="$<TARGET_FILE:alongside-vessel>"
  ALONGSIDE_FOLLOWER_BIN="$<TARGET_FILE:alongside-follower>"
  ALONGSIDE_MONITOR_BIN="$<TARGET_FILE:alongside-monitor>"
  ALONGSIDE_RECORD_BIN="$<TARGET_FILE:alongside-record>"
  ALONGSIDE_REPLAY_BIN="$<TARGET_FILE:alongside-replay>"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
add_dependencies(security_app_test alongside-leader alongside-vessel alongside-follower
  alongside-monitor alongside-record alongside-replay)
