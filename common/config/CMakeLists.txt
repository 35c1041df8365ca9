# alongside::config: the scenario schema (scenario.proto), its loader and validator, and the
# builtin scenarios.
#
# Consumers include "common/config/scenario_loader.h" and "common/config/scenario.pb.h".

# Repository root: protoc import root and the include root for "common/config/...".
get_filename_component(_alongside_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")

# --- Generated protobuf code ----------------------------------------------------------------
# protoc is run with the repository root as import path, so the proto is known as
# "common/config/scenario.proto" and the header lands in gen/common/config/scenario.pb.h.
# It is built in its own object library so our warning flags (-Werror, -Wconversion) do not
# apply to it, and its include directory is SYSTEM so consumers' flags do not either.
set(_proto "${CMAKE_CURRENT_SOURCE_DIR}/scenario.proto")
set(_pb_h "${_gen_dir}/common/config/scenario.pb.h")
set(_pb_cc "${_gen_dir}/common/config/scenario.pb.cc")
# protobuf's own include directories are passed too, for google/protobuf/descriptor.proto.
set(_pb_incs "$<TARGET_PROPERTY:protobuf::libprotobuf,INTERFACE_INCLUDE_DIRECTORIES>")
add_custom_command(
  OUTPUT "${_pb_h}" "${_pb_cc}"
  COMMAND protobuf::protoc "--cpp_out=${_gen_dir}" "-I${_alongside_root}"
          "$<$<BOOL:${_pb_incs}>:-I$<JOIN:${_pb_incs},;-I>>" "${_proto}"
  DEPENDS "${_proto}" protobuf::protoc
  COMMENT "Generating C++ from common/config/scenario.proto"
  COMMAND_EXPAND_LISTS
  VERBATIM)

add_library(alongside_config_proto OBJECT "${_pb_cc}" "${_pb_h}")
target_include_directories(alongside_config_proto SYSTEM PUBLIC "$<BUILD_INTERFACE:${_gen_dir}>")
target_link_libraries(alongside_config_proto PUBLIC protobuf::libprotobuf)
set_target_properties(alongside_config_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# --- Builtin scenarios, embedded as raw string literals ---------------------------------------
# Ids come from the file names: scenarios/t5_1.pbtxt -> "t5.1".
set(_scenarios
    scenarios/t3_1.pbtxt
    scenarios/t3_2.pbtxt
    scenarios/t3_3.pbtxt
    scenarios/t4_1.pbtxt
    scenarios/t4_2.pbtxt
    scenarios/t4_4.pbtxt
    scenarios/t4_4m.pbtxt
    scenarios/t5_1.pbtxt
    scenarios/t5_2.pbtxt
    scenarios/ais_oc.pbtxt
    scenarios/ais_oc_10hz.pbtxt
    scenarios/ais_oc_8kn.pbtxt
    scenarios/ais_vv.pbtxt
    scenarios/ais_vv_10hz.pbtxt
    scenarios/ais_vv_8kn.pbtxt)
list(TRANSFORM _scenarios PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")
set(_embedded_cc "${_gen_dir}/common/config/builtin_scenarios_data.cc")
add_custom_command(
  OUTPUT "${_embedded_cc}"
  COMMAND "${CMAKE_COMMAND}" "-DOUTPUT=${_embedded_cc}"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/embed_scenarios.cmake" -- ${_scenarios}
  DEPENDS ${_scenarios} "${CMAKE_CURRENT_SOURCE_DIR}/embed_scenarios.cmake"
  COMMENT "Embedding builtin scenarios"
  VERBATIM)

# --- The library ------------------------------------------------------------------------------
add_library(alongside_config
  scenario_loader.cc
  scenario_loader.h
  builtin_scenarios.h
  "${_embedded_cc}")
add_library(alongside::config ALIAS alongside_config)
target_include_directories(alongside_config PUBLIC "$<BUILD_INTERFACE:${_alongside_root}>")
target_link_libraries(alongside_config PUBLIC alongside_config_proto protobuf::libprotobuf
                                              Eigen3::Eigen)
alongside_target_options(alongside_config)
