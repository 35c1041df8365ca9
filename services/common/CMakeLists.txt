# alongside::service_common: the edge every fleet process shares (exit codes, topics, defaults,
# CLI validators, logging, signal handling).
add_library(alongside_service_common fleet.cc audit.cc)
add_library(alongside::service_common ALIAS alongside_service_common)
target_include_directories(alongside_service_common PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_service_common PUBLIC alongside::scaled_clock alongside::sim
                                                      alongside::config CLI11::CLI11 spdlog::spdlog
                                               PRIVATE nlohmann_json::nlohmann_json)
alongside_target_options(alongside_service_common)

# alongside::service_ship: a simulated ship's AIS position fix and static data (DDS-free, no
# logging), shared by the leader and vessel cores.
add_library(alongside_service_ship ship.cc)
add_library(alongside::service_ship ALIAS alongside_service_ship)
target_include_directories(alongside_service_ship PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_service_ship PUBLIC alongside::model alongside::ais)
alongside_target_options(alongside_service_ship)

# alongside::gnuplot: runs gnuplot on a script (alongside-sim's and alongside-report's figures).
add_library(alongside_gnuplot gnuplot.cc)
add_library(alongside::gnuplot ALIAS alongside_gnuplot)
target_include_directories(alongside_gnuplot PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
alongside_target_options(alongside_gnuplot)
