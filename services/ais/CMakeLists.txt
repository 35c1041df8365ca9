# alongside-ais: the AIS gateway (issue 7, item 2). NMEA 0183 over UDP / TCP / files <-> the
# fleet's DDS topics. docs/ais_gateway.md.
# alongside::ais_gateway_core: routing, merging, rate limits, allow / deny, times (no DDS, no
# sockets).
add_library(alongside_ais_gateway_core gateway_core.cc)
add_library(alongside::ais_gateway_core ALIAS alongside_ais_gateway_core)
target_include_directories(alongside_ais_gateway_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_ais_gateway_core PUBLIC alongside::nmea alongside::ais)
alongside_target_options(alongside_ais_gateway_core)

add_executable(alongside-ais main.cc net.cc)
target_link_libraries(alongside-ais PRIVATE
  alongside::ais_gateway_core alongside::nmea alongside::ais alongside::dds alongside::dds_runtime
  alongside::scaled_clock alongside::service_common nlohmann_json::nlohmann_json spdlog::spdlog
  CLI11::CLI11)
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-ais PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-ais)
install(TARGETS alongside-ais RUNTIME DESTINATION bin)
