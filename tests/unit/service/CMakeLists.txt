# Unit tests for alongside::service_common (services/common): the audit log (issue 9).
alongside_add_gtest(service_audit_test
  SOURCES audit_test.cc
  LIBS alongside::service_common nlohmann_json::nlohmann_json
  LABELS unit)
