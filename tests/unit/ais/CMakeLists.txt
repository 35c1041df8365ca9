alongside_add_gtest(ais_test
  SOURCES ais_test.cc
  LIBS alongside::ais alongside::model
  LABELS unit)
