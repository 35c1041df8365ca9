# alongside-fleet: starts the fleet of a deployment file (deployment.proto, text format) on this
# machine, files and prefixes the logs, reports deaths and stops everything on SIGINT/SIGTERM.

# --- Generated protobuf code (as common/config does for scenario.proto) ----------------------
# protoc runs with the repository root as import path, so the header lands in
# gen/services/fleet/deployment.pb.h; its own object library keeps our -Werror flags off it,
# and its include directory is SYSTEM so consumers' flags do not apply either.
get_filename_component(_fleet_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(_fleet_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")
set(_fleet_proto "${CMAKE_CURRENT_SOURCE_DIR}/deployment.proto")
set(_fleet_pb_h "${_fleet_gen_dir}/services/fleet/deployment.pb.h")
set(_fleet_pb_cc "${_fleet_gen_dir}/services/fleet/deployment.pb.cc")
set(_fleet_pb_incs "$<TARGET_PROPERTY:protobuf::libprotobuf,INTERFACE_INCLUDE_DIRECTORIES>")
add_custom_command(
  OUTPUT "${_fleet_pb_h}" "${_fleet_pb_cc}"
  COMMAND protobuf::protoc "--cpp_out=${_fleet_gen_dir}" "-I${_fleet_root}"
          "$<$<BOOL:${_fleet_pb_incs}>:-I$<JOIN:${_fleet_pb_incs},;-I>>" "${_fleet_proto}"
  DEPENDS "${_fleet_proto}" protobuf::protoc
  COMMENT "Generating C++ from services/fleet/deployment.proto"
  COMMAND_EXPAND_LISTS
  VERBATIM)
add_library(alongside_fleet_proto OBJECT "${_fleet_pb_cc}" "${_fleet_pb_h}")
target_include_directories(alongside_fleet_proto SYSTEM PUBLIC "$<BUILD_INTERFACE:${_fleet_gen_dir}>")
target_link_libraries(alongside_fleet_proto PUBLIC protobuf::libprotobuf)

# alongside::fleet_deployment: load and check a deployment, resolve binaries, build command
# lines (no process handling).
add_library(alongside_fleet_deployment deployment.cc deployment.h)
add_library(alongside::fleet_deployment ALIAS alongside_fleet_deployment)
target_include_directories(alongside_fleet_deployment PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_fleet_deployment
  PUBLIC alongside_fleet_proto protobuf::libprotobuf
  PRIVATE alongside::config alongside::security spdlog::spdlog)
alongside_target_options(alongside_fleet_deployment)

# alongside-fleet: the launcher.
add_executable(alongside-fleet main.cc launcher.cc launcher.h)
target_link_libraries(alongside-fleet PRIVATE
  alongside::fleet_deployment alongside::service_common spdlog::spdlog CLI11::CLI11)
# Profiles file given to every process when the deployment names none and
# FASTDDS_DEFAULT_PROFILES_FILE is unset (as for the other fleet processes).
target_compile_definitions(alongside-fleet PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
  ALONGSIDE_DEV_PKI_DIR="${ALONGSIDE_DEV_PKI_DIR}")
alongside_target_options(alongside-fleet)
add_dependencies(alongside-fleet alongside_dev_pki)
install(TARGETS alongside-fleet RUNTIME DESTINATION bin)
