# alongside::follower_core: sample acceptance, measurement assembly, leader-frame errors, the
# command / status builders and the control step (follower::Coordinator) of the follower (no DDS).
add_library(alongside_follower_core follower_core.cc coordinator.cc)
add_library(alongside::follower_core ALIAS alongside_follower_core)
target_include_directories(alongside_follower_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_follower_core PUBLIC alongside::sim alongside::ais)
alongside_target_options(alongside_follower_core)

# alongside::follower_options: alongside-follower's command line (CLI11) and its FollowerConfig,
# shared by the live follower and --rerun.
add_library(alongside_follower_options follower_options.cc)
add_library(alongside::follower_options ALIAS alongside_follower_options)
target_link_libraries(alongside_follower_options PUBLIC
  alongside::follower_core alongside::service_common alongside::config CLI11::CLI11 spdlog::spdlog)
alongside_target_options(alongside_follower_options)

# alongside::follower_rerun: the control step re-run on a recorded voyage (record::Voyage, a
# header of common/record) and the thrust compared (issue 8).
add_library(alongside_follower_rerun rerun.cc)
add_library(alongside::follower_rerun ALIAS alongside_follower_rerun)
target_link_libraries(alongside_follower_rerun PUBLIC alongside::follower_core
                                               PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
alongside_target_options(alongside_follower_rerun)

# alongside-follower: runs the scenario's coordination scheme on the leader's PositionReports
# and the own ship's OwnShipState, publishes ThrustCommand and CoordinationStatus over Fast DDS;
# --rerun LOG re-runs a recorded MCAP log offline.
add_executable(alongside-follower main.cc)
target_link_libraries(alongside-follower PRIVATE
  alongside::follower_core alongside::follower_options alongside::follower_rerun alongside::sim
  alongside::config alongside::ais alongside::dds alongside::dds_runtime alongside::scaled_clock
  alongside::service_common spdlog::spdlog CLI11::CLI11)
# The log reader (common/record read_voyage, issue 8) once it is built.
file(READ "${PROJECT_SOURCE_DIR}/common/record/voyage.h" _alongside_voyage_h)
if(TARGET alongside_record AND _alongside_voyage_h MATCHES "read_voyage\\(")
  target_link_libraries(alongside-follower PRIVATE alongside_record)
  target_compile_definitions(alongside-follower PRIVATE ALONGSIDE_HAVE_READ_VOYAGE=1)
endif()
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-follower PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-follower)
install(TARGETS alongside-follower RUNTIME DESTINATION bin)
