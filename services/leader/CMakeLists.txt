# alongside::leader_core: the leader plant under its autopilot and its AIS fix (no DDS).
add_library(alongside_leader_core leader_core.cc)
add_library(alongside::leader_core ALIAS alongside_leader_core)
target_include_directories(alongside_leader_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_leader_core PUBLIC alongside::sim alongside::ais alongside::service_ship)
alongside_target_options(alongside_leader_core)

# alongside-leader: simulates the main ship and publishes its PositionReport and
# StaticVoyageData over Fast DDS.
add_executable(alongside-leader main.cc)
target_link_libraries(alongside-leader PRIVATE
  alongside::leader_core alongside::sim alongside::config alongside::ais alongside::dds
  alongside::dds_runtime alongside::scaled_clock alongside::service_common spdlog::spdlog CLI11::CLI11)
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-leader PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-leader)
install(TARGETS alongside-leader RUNTIME DESTINATION bin)
