# alongside::sim: the closed-loop simulator (simulation.h is Eigen only), its outputs (CSV,
# summary JSON) and the mapping from the scenario config to a run. The link model's AIS mode
# goes through the AIS codec (alongside::ais, alongside::nmea).
add_library(alongside_sim
  simulation.cc
  output.cc
  scenario_setup.cc
  studies.cc
  link_model.cc
)
add_library(alongside::sim ALIAS alongside_sim)
target_include_directories(alongside_sim PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_sim
  PUBLIC alongside::control alongside::model alongside::config alongside::ais
  PRIVATE alongside::nmea nlohmann_json::nlohmann_json)
alongside_target_options(alongside_sim)
