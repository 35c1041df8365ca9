# The MCAP interop check (issue 8): logs written by alongside::mcap read by an independent
# implementation, Foxglove's @mcap/core with protobufjs, in Node (check_mcap.mjs); and the
# reverse, logs written by @mcap/core's McapWriter (write_mcap.mjs) read by alongside::mcap.
#
# The npm packages are installed at build time into the build tree (never the source tree,
# nothing from npm is committed), as services/monitor/web/CMakeLists.txt does for uPlot:
#   ${CMAKE_CURRENT_BINARY_DIR}/npm/{package.json, package-lock.json, node_modules/,
#                                    check_mcap.mjs}
# Run the checker on any log with
#   node build/tests/interop/mcap/npm/check_mcap.mjs LOG [--no-messages] [--max-messages N]
# (ALONGSIDE_CHECK_MCAP_SCRIPT in the parent scope names the copy).

find_program(ALONGSIDE_NPM_EXECUTABLE npm)
find_program(ALONGSIDE_NODE node)
if(NOT ALONGSIDE_NPM_EXECUTABLE OR NOT ALONGSIDE_NODE)
  # Registered, and failing, so that CI cannot pass by skipping it.
  add_test(NAME McapInterop.NodeMissing
    COMMAND sh -c "echo 'node/npm not found at configure time: apt-get install nodejs npm (deploy/install-deps.sh) and re-run cmake' >&2; exit 1")
  set_tests_properties(McapInterop.NodeMissing PROPERTIES LABELS unit)
  return()
endif()

set(_npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(_npm_stamp ${_npm_dir}/npm-ci.stamp)
set(_script ${_npm_dir}/check_mcap.mjs)
set(_writer_script ${_npm_dir}/write_mcap.mjs)
file(MAKE_DIRECTORY ${_npm_dir})
add_custom_command(
  OUTPUT ${_npm_stamp}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${_npm_dir}
  COMMAND ${ALONGSIDE_NPM_EXECUTABLE} ci --prefer-offline --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${_npm_stamp}
  WORKING_DIRECTORY ${_npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "MCAP interop: npm ci (@mcap/core, protobufjs, fzstd) in ${_npm_dir}"
  VERBATIM)
add_custom_command(
  OUTPUT ${_script} ${_writer_script}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/check_mcap.mjs
          ${CMAKE_CURRENT_SOURCE_DIR}/write_mcap.mjs ${_npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/check_mcap.mjs ${CMAKE_CURRENT_SOURCE_DIR}/write_mcap.mjs
          ${_npm_stamp}
  COMMENT "MCAP interop: check_mcap.mjs, write_mcap.mjs -> ${_npm_dir}"
  VERBATIM)
add_custom_target(alongside_mcap_interop_node ALL DEPENDS ${_npm_stamp} ${_script}
                                                          ${_writer_script})
set(ALONGSIDE_CHECK_MCAP_SCRIPT ${_script} PARENT_SCOPE)

# The test schema, compiled as common/config/CMakeLists.txt compiles scenario.proto: its own
# object library (generated code without our warning flags), SYSTEM include directory.
set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(_proto ${CMAKE_CURRENT_SOURCE_DIR}/interop_test.proto)
set(_pb_h ${_gen_dir}/interop_test.pb.h)
set(_pb_cc ${_gen_dir}/interop_test.pb.cc)
set(_pb_incs "$<TARGET_PROPERTY:protobuf::libprotobuf,INTERFACE_INCLUDE_DIRECTORIES>")
file(MAKE_DIRECTORY ${_gen_dir})
add_custom_command(
  OUTPUT ${_pb_h} ${_pb_cc}
  COMMAND protobuf::protoc "--cpp_out=${_gen_dir}" "-I${CMAKE_CURRENT_SOURCE_DIR}"
          "$<$<BOOL:${_pb_incs}>:-I$<JOIN:${_pb_incs},;-I>>" ${_proto}
  DEPENDS ${_proto} protobuf::protoc
  COMMENT "Generating C++ from tests/interop/mcap/interop_test.proto"
  COMMAND_EXPAND_LISTS
  VERBATIM)
add_library(alongside_mcap_interop_proto OBJECT ${_pb_cc} ${_pb_h})
target_include_directories(alongside_mcap_interop_proto SYSTEM PUBLIC ${_gen_dir})
target_link_libraries(alongside_mcap_interop_proto PUBLIC protobuf::libprotobuf)

alongside_add_gtest(mcap_interop_test
  SOURCES mcap_interop_test.cc
  LIBS alongside::mcap alongside_mcap_interop_proto protobuf::libprotobuf
       nlohmann_json::nlohmann_json
  LABELS unit)
add_dependencies(mcap_interop_test alongside_mcap_interop_node)
target_compile_definitions(mcap_interop_test PRIVATE ALONGSIDE_NODE="${ALONGSIDE_NODE}"
                                                     ALONGSIDE_CHECK_MCAP="${_script}"
                                                     ALONGSIDE_WRITE_MCAP="${_writer_script}")
