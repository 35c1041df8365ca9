alongside_add_gtest(manipulator_test
  SOURCES ../model/two_link_arm_test.cc ../control/trapezoid_line_test.cc
  LIBS alongside::control
  LABELS unit)
