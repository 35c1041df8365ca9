# alongside::model: Euler-Lagrange models, the 3-DOF vessel, disturbances and the RK4 plant.
# Eigen only: no DDS, Protobuf or logging.
add_library(alongside_model
  vessel.cc
  plant.cc
  disturbances.cc
  two_link_arm.cc
)
add_library(alongside::model ALIAS alongside_model)
target_include_directories(alongside_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_model PUBLIC Eigen3::Eigen)
alongside_target_options(alongside_model)
