# alongside::traffic_core: simulated AIS traffic (tracks, identities, AIS fields; no DDS).
add_library(alongside_traffic_core traffic_core.cc)
add_library(alongside::traffic_core ALIAS alongside_traffic_core)
target_include_directories(alongside_traffic_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_traffic_core PUBLIC alongside::ais alongside::service_ship)
alongside_target_options(alongside_traffic_core)

# alongside-traffic: N simulated AIS vessels publishing PositionReport and StaticVoyageData over
# Fast DDS (the console's load tests and demos).
add_executable(alongside-traffic main.cc)
target_link_libraries(alongside-traffic PRIVATE
  alongside::traffic_core alongside::ais alongside::dds alongside::dds_runtime
  alongside::scaled_clock alongside::service_common spdlog::spdlog CLI11::CLI11)
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-traffic PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-traffic)
install(TARGETS alongside-traffic RUNTIME DESTINATION bin)
