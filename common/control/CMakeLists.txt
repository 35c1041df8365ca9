# alongside::control: reference vehicle, leader autopilot and manoeuvre plans, coordination
# schemes. Eigen only: no DDS, Protobuf or logging.
add_library(alongside_control
  reference_vehicle.cc
  manoeuvre_plan.cc
  leader_autopilot.cc
  measurement_front_end.cc
  observer_controller.cc
  trapezoid_line.cc
  virtual_vehicle.cc
  dead_reckoning.cc
  report_blend.cc
)
add_library(alongside::control ALIAS alongside_control)
target_include_directories(alongside_control PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_control PUBLIC alongside::model Eigen3::Eigen)
alongside_target_options(alongside_control)
