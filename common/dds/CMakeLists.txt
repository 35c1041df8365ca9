# alongside::dds: the thin adapter between the generated DDS types (alongside::dds_types,
# idl/alongside.idl) and the plain alongside::ais structs. Field copies only; validation and
# unit conversion live in alongside::ais.
add_library(alongside_dds
  adapter.cc
)
add_library(alongside::dds ALIAS alongside_dds)
target_include_directories(alongside_dds PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_dds PUBLIC alongside::ais alongside::dds_types)
alongside_target_options(alongside_dds)

# alongside::dds_runtime: RAII Fast DDS participant, profile-named typed writers and readers
# with link statistics (runtime.h). QoS lives in deploy/qos/alongside_profiles.xml.
add_library(alongside_dds_runtime
  runtime.cc
)
add_library(alongside::dds_runtime ALIAS alongside_dds_runtime)
target_include_directories(alongside_dds_runtime PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_dds_runtime PUBLIC alongside::dds_types fastrtps)
alongside_target_options(alongside_dds_runtime)

# alongside::scaled_clock: the shared (optionally faster than wall) scenario clock,
# interruptible sleeps (scaled_clock.h). No DDS dependency.
add_library(alongside_scaled_clock
  scaled_clock.cc
)
add_library(alongside::scaled_clock ALIAS alongside_scaled_clock)
target_include_directories(alongside_scaled_clock PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
alongside_target_options(alongside_scaled_clock)
