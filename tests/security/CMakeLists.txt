# DDS Security with real participants (issue 9, docs/security.md). SECURE: these tests make
# their own PKIs (deploy/security/make-pki.sh) and run the processes secured.
set(_security_defs
  ALONGSIDE_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh"
  ALONGSIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# DDS-level: no certificate, no permission, tampered or bad files (security_dds_test.cc).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/security_dds_test.cc)
  include(${CMAKE_CURRENT_SOURCE_DIR}/security_dds_test.cmake OPTIONAL)
endif()
# Application-level: replayed and spoofed leader reports (security_app_test.cc).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/security_app_test.cc)
  include(${CMAKE_CURRENT_SOURCE_DIR}/security_app_test.cmake OPTIONAL)
endif()
