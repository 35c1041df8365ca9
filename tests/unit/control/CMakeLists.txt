alongside_add_gtest(control_test
  SOURCES reference_vehicle_test.cc manoeuvre_plan_test.cc observer_controller_test.cc
          virtual_vehicle_test.cc dead_reckoning_test.cc report_blend_test.cc
  LIBS alongside::control
  LABELS unit)
