# Unit tests for alongside::fleet_deployment (services/fleet): hosts in a deployment and
# alongside-fleet --emit-systemd (issue 10, docs/hosts.md). Added by tests/unit/CMakeLists.txt
# (add_subdirectory(fleet)) or, until then, by tests/integration/multihost_test.cmake.
alongside_add_gtest(fleet_systemd_test
  SOURCES fleet_systemd_test.cc
  LIBS alongside::fleet_deployment
  LABELS unit)
target_compile_definitions(fleet_systemd_test PRIVATE
  ALONGSIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ALONGSIDE_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
