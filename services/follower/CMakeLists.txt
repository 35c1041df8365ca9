# alongside::follower_core: sample acceptance, measurement assembly, leader-frame errors and the
# command / status builders of the follower (no DDS).
add_library(alongside_follower_core follower_core.cc)
add_library(alongside::follower_core ALIAS alongside_follower_core)
target_include_directories(alongside_follower_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_follower_core PUBLIC alongside::sim alongside::ais)
alongside_target_options(alongside_follower_core)

# alongside-follower: runs the scenario's coordination scheme on the leader's PositionReports
# and the own ship's OwnShipState, publishes ThrustCommand and CoordinationStatus over Fast DDS.
add_executable(alongside-follower main.cc)
target_link_libraries(alongside-follower PRIVATE
  alongside::follower_core alongside::sim alongside::config alongside::ais alongside::dds
  alongside::dds_runtime alongside::scaled_clock alongside::service_common spdlog::spdlog CLI11::CLI11)
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-follower PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-follower)
install(TARGETS alongside-follower RUNTIME DESTINATION bin)
