# alongside::recorder_core: what alongside-record writes for each sample (no DDS entities).
add_library(alongside_recorder_core recorder.cc)
add_library(alongside::recorder_core ALIAS alongside_recorder_core)
target_include_directories(alongside_recorder_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_recorder_core PUBLIC alongside::ais alongside::dds alongside::mcap
  alongside::record)
alongside_target_options(alongside_recorder_core)

# alongside-record: the fleet's DDS topics into an MCAP log (issue 8, docs/recording.md).
add_executable(alongside-record main.cc)
target_link_libraries(alongside-record PRIVATE
  alongside::recorder_core alongside::dds_runtime alongside::scaled_clock
  alongside::service_common spdlog::spdlog CLI11::CLI11)
target_compile_definitions(alongside-record PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-record)
install(TARGETS alongside-record RUNTIME DESTINATION bin)
