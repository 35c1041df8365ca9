# Unit tests for alongside::security (issue 9): check_identity on PKIs made by
# deploy/security/make-pki.sh in a fresh temporary directory (needs bash and openssl).
alongside_add_gtest(security_identity_test
  SOURCES identity_test.cc
  LIBS alongside::security
  LABELS unit)
target_compile_definitions(security_identity_test PRIVATE
  ALONGSIDE_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
