# alongside::monitor_core: per-topic acceptance and counts, the fleet picture, the monitor's own
# formation measurement, alarms, and the JSON Lines / terminal renderings (no DDS, no logging).
add_library(alongside_monitor_core monitor_core.cc)
add_library(alongside::monitor_core ALIAS alongside_monitor_core)
target_include_directories(alongside_monitor_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_monitor_core PUBLIC alongside::control alongside::model alongside::ais
                                             PRIVATE nlohmann_json::nlohmann_json)
alongside_target_options(alongside_monitor_core)

# alongside-monitor: subscribes to all six topics, writes a JSON Lines status stream and a live
# terminal summary.
add_executable(alongside-monitor main.cc)
target_link_libraries(alongside-monitor PRIVATE
  alongside::monitor_core alongside::sim alongside::config alongside::ais alongside::dds
  alongside::dds_runtime alongside::scaled_clock alongside::service_common spdlog::spdlog CLI11::CLI11)
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-monitor PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-monitor)
install(TARGETS alongside-monitor RUNTIME DESTINATION bin)
