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
