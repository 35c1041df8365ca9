# alongside::report_core (issue 8): a recorded voyage (record::Voyage) -> per run and per phase
# errors (thesis Table 3.4 form), settling time, thrust, saturation and link figures, and their
# markdown / JSON / gnuplot renderings (no DDS, no MCAP, no logging; voyage.h is header-only
# here, so the core and its tests build without the MCAP reader).
add_library(alongside_report_core report_core.cc report_render.cc)
add_library(alongside::report_core ALIAS alongside_report_core)
target_include_directories(alongside_report_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_report_core PUBLIC alongside::ais
                                            PRIVATE alongside::gnuplot nlohmann_json::nlohmann_json)
alongside_target_options(alongside_report_core)

# alongside-report: reads a log with record::read_voyage (MCAP through alongside::mcap) and writes
# the report; --csv through record::write_csv.
if(TARGET alongside_record AND TARGET alongside_mcap)
  add_executable(alongside-report main.cc)
  target_link_libraries(alongside-report PRIVATE alongside::report_core alongside::record
                                                 alongside::service_common spdlog::spdlog
                                                 CLI11::CLI11)
  alongside_target_options(alongside-report)
  install(TARGETS alongside-report RUNTIME DESTINATION bin)
endif()
