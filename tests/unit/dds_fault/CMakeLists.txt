# The fault profile loader and the loss models of alongside::dds_fault (no DDS traffic).
alongside_add_gtest(dds_fault_test
  SOURCES fault_profile_test.cc fault_model_test.cc
  LIBS alongside::dds_fault
  LABELS unit)
target_compile_definitions(dds_fault_test PRIVATE
  ALONGSIDE_FAULTS_DIR="${PROJECT_SOURCE_DIR}/deploy/faults")
