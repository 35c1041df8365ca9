alongside_add_gtest(model_test
  SOURCES vessel_test.cc angles_test.cc froude_test.cc
  LIBS alongside::model
  LABELS unit)
