# alongside::vessel_core: the supply vessel's plant under accepted thrust commands, the command
# acceptance and staleness rules, and the own-ship fix of its state (no DDS).
add_library(alongside_vessel_core vessel_core.cc)
add_library(alongside::vessel_core ALIAS alongside_vessel_core)
target_include_directories(alongside_vessel_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_vessel_core PUBLIC alongside::sim alongside::ais alongside::service_ship)
alongside_target_options(alongside_vessel_core)

# alongside-vessel: simulates the supply vessel under ThrustCommands and publishes its
# OwnShipState and StaticVoyageData over Fast DDS.
add_executable(alongside-vessel main.cc)
target_link_libraries(alongside-vessel PRIVATE
  alongside::vessel_core alongside::sim alongside::config alongside::ais alongside::dds
  alongside::dds_runtime alongside::scaled_clock alongside::service_common spdlog::spdlog CLI11::CLI11)
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-vessel PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-vessel)
install(TARGETS alongside-vessel RUNTIME DESTINATION bin)
