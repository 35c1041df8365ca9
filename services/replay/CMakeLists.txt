# alongside::replay_core: which samples of a voyage are republished, in which order and with
# which times (no DDS).
add_library(alongside_replay_core replay_core.cc)
add_library(alongside::replay_core ALIAS alongside_replay_core)
target_include_directories(alongside_replay_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_replay_core PUBLIC alongside::ais alongside::record)
alongside_target_options(alongside_replay_core)

# alongside-replay: a recorded MCAP log back onto DDS (issue 8, docs/recording.md).
add_executable(alongside-replay main.cc)
target_link_libraries(alongside-replay PRIVATE
  alongside::replay_core alongside::dds alongside::dds_runtime alongside::scaled_clock
  alongside::service_common spdlog::spdlog CLI11::CLI11)
target_compile_definitions(alongside-replay PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-replay)
install(TARGETS alongside-replay RUNTIME DESTINATION bin)
