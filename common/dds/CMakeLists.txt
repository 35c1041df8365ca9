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
target_link_libraries(alongside_dds_runtime PUBLIC alongside::dds_types fastrtps PRIVATE alongside::security)
alongside_target_options(alongside_dds_runtime)

# alongside::scaled_clock: the shared (optionally faster than wall) scenario clock,
# interruptible sleeps (scaled_clock.h). No DDS dependency.
add_library(alongside_scaled_clock
  scaled_clock.cc
)
add_library(alongside::scaled_clock ALIAS alongside_scaled_clock)
target_include_directories(alongside_scaled_clock PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
alongside_target_options(alongside_scaled_clock)

# alongside::dds_fault: in-process fault injection (issue 5): the fault profile schema
# (fault_profile.proto, strict text-format loader fault_profile.h), the loss/delay models
# (fault_model.h, no DDS) and the ChainingTransport decorator over UDPv4 (fault_transport.h).
# docs/fault_injection.md. The generated code is its own object library so -Werror does not
# apply to it, and its include directory is SYSTEM so consumers' flags do not either.
get_filename_component(_alongside_dds_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(_fault_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")
set(_fault_proto "${CMAKE_CURRENT_SOURCE_DIR}/fault_profile.proto")
set(_fault_pb_h "${_fault_gen_dir}/common/dds/fault_profile.pb.h")
set(_fault_pb_cc "${_fault_gen_dir}/common/dds/fault_profile.pb.cc")
add_custom_command(
  OUTPUT "${_fault_pb_h}" "${_fault_pb_cc}"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${_fault_gen_dir}"
  COMMAND protobuf::protoc "--cpp_out=${_fault_gen_dir}" "-I${_alongside_dds_root}"
          "${_fault_proto}"
  DEPENDS "${_fault_proto}" protobuf::protoc
  COMMENT "Generating C++ from common/dds/fault_profile.proto"
  VERBATIM)
add_library(alongside_dds_fault_proto OBJECT "${_fault_pb_cc}" "${_fault_pb_h}")
target_include_directories(alongside_dds_fault_proto SYSTEM PUBLIC
  "$<BUILD_INTERFACE:${_fault_gen_dir}>")
target_link_libraries(alongside_dds_fault_proto PUBLIC protobuf::libprotobuf)
set_target_properties(alongside_dds_fault_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(alongside_dds_fault
  fault_model.cc
  fault_profile.cc
  fault_transport.cc
)
add_library(alongside::dds_fault ALIAS alongside_dds_fault)
target_include_directories(alongside_dds_fault PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_dds_fault
  PUBLIC alongside_dds_fault_proto protobuf::libprotobuf fastrtps
  PRIVATE spdlog::spdlog)
alongside_target_options(alongside_dds_fault)
# The dds_runtime hook (ParticipantOptions::fault_profile).
target_link_libraries(alongside_dds_runtime PUBLIC alongside::dds_fault PRIVATE spdlog::spdlog)
