# alongside::follower_core: sample acceptance, measurement assembly, leader-frame errors, the
# command / status builders and the control step (follower::Coordinator) of the follower (no DDS).
add_library(alongside_follower_core follower_core.cc coordinator.cc)
add_library(alongside::follower_core ALIAS alongside_follower_core)
target_include_directories(alongside_follower_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_follower_core PUBLIC alongside::sim alongside::ais)
alongside_target_options(alongside_follower_core)

# --- alongside::follower_pairs: the --pairs file (pairs.proto, text format) and the checks
# between pairs of one leader (issue 10). Generated as services/fleet does deployment.proto.
get_filename_component(_follower_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(_pairs_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")
set(_pairs_proto "${CMAKE_CURRENT_SOURCE_DIR}/pairs.proto")
set(_pairs_pb_h "${_pairs_gen_dir}/services/follower/pairs.pb.h")
set(_pairs_pb_cc "${_pairs_gen_dir}/services/follower/pairs.pb.cc")
set(_pairs_pb_incs "$<TARGET_PROPERTY:protobuf::libprotobuf,INTERFACE_INCLUDE_DIRECTORIES>")
add_custom_command(
  OUTPUT "${_pairs_pb_h}" "${_pairs_pb_cc}"
  COMMAND protobuf::protoc "--cpp_out=${_pairs_gen_dir}" "-I${_follower_root}"
          "$<$<BOOL:${_pairs_pb_incs}>:-I$<JOIN:${_pairs_pb_incs},;-I>>" "${_pairs_proto}"
  DEPENDS "${_pairs_proto}" protobuf::protoc
  COMMENT "Generating C++ from services/follower/pairs.proto"
  COMMAND_EXPAND_LISTS
  VERBATIM)
add_library(alongside_follower_pairs_proto OBJECT "${_pairs_pb_cc}" "${_pairs_pb_h}")
target_include_directories(alongside_follower_pairs_proto SYSTEM PUBLIC
                           "$<BUILD_INTERFACE:${_pairs_gen_dir}>")
target_link_libraries(alongside_follower_pairs_proto PUBLIC protobuf::libprotobuf)
add_library(alongside_follower_pairs pairs.cc)
add_library(alongside::follower_pairs ALIAS alongside_follower_pairs)
target_include_directories(alongside_follower_pairs PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_follower_pairs
  PUBLIC alongside::control Eigen3::Eigen
  PRIVATE alongside_follower_pairs_proto protobuf::libprotobuf)
alongside_target_options(alongside_follower_pairs)

# alongside::follower_options: alongside-follower's command line (CLI11) and its FollowerConfig,
# shared by the live follower and --rerun.
add_library(alongside_follower_options follower_options.cc)
add_library(alongside::follower_options ALIAS alongside_follower_options)
target_link_libraries(alongside_follower_options PUBLIC
  alongside::follower_core alongside::service_common alongside::config CLI11::CLI11 spdlog::spdlog)
alongside_target_options(alongside_follower_options)

# alongside::follower_rerun: the control step re-run on a recorded voyage (record::Voyage, a
# header of common/record) and the thrust compared (issue 8).
add_library(alongside_follower_rerun rerun.cc)
add_library(alongside::follower_rerun ALIAS alongside_follower_rerun)
target_link_libraries(alongside_follower_rerun PUBLIC alongside::follower_core
                                               PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
alongside_target_options(alongside_follower_rerun)

# alongside-follower: runs the scenario's coordination scheme on the leader's PositionReports
# and the own ship's OwnShipState, publishes ThrustCommand and CoordinationStatus over Fast DDS;
# --rerun LOG re-runs a recorded MCAP log offline.
add_executable(alongside-follower main.cc)
target_link_libraries(alongside-follower PRIVATE
  alongside::follower_core alongside::follower_options alongside::follower_rerun
  alongside::follower_pairs alongside::sim
  alongside::config alongside::ais alongside::dds alongside::dds_runtime alongside::scaled_clock
  alongside::service_common spdlog::spdlog CLI11::CLI11)
# The log reader (common/record read_voyage, issue 8) once it is built.
file(READ "${PROJECT_SOURCE_DIR}/common/record/voyage.h" _alongside_voyage_h)
if(TARGET alongside_record AND _alongside_voyage_h MATCHES "read_voyage\\(")
  target_link_libraries(alongside-follower PRIVATE alongside_record)
  target_compile_definitions(alongside-follower PRIVATE ALONGSIDE_HAVE_READ_VOYAGE=1)
endif()
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given.
target_compile_definitions(alongside-follower PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml")
alongside_target_options(alongside-follower)
install(TARGETS alongside-follower RUNTIME DESTINATION bin)
