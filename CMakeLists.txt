cmake_minimum_required(VERSION 3.25)
project(alongside VERSION 0.1.0 LANGUAGES CXX)

# Project-prefixed options (spdlog style).
option(ALONGSIDE_BUILD_TESTS "Build the unit, scenario and integration tests" ON)
option(ALONGSIDE_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
option(ALONGSIDE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ALONGSIDE_WERROR "Treat warnings as errors on our targets" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

# alongside_target_options(<target>): warnings (as errors) and sanitizers, per target.
function(alongside_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor)
  if(ALONGSIDE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 at -O3 reports std::string copies inside libstdc++ as overlapping memcpy
    # (GCC bug 105329, a false positive); keep the warning off rather than -Werror on it.
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(ALONGSIDE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# The development PKI (issue 9, docs/security.md): a CA, a governance and the default fleet's
# identities, made by deploy/security/make-pki.sh dev-fleet into the build tree, so that the
# default deployment and deploy/demo.sh run secured out of the box. For development only: its
# CA key sits beside it; a real fleet makes its own PKI (docs/security.md).
set(ALONGSIDE_DEV_PKI_DIR "${CMAKE_BINARY_DIR}/security/dev-pki")
add_custom_command(
  OUTPUT "${ALONGSIDE_DEV_PKI_DIR}/identity_ca.pem"
  COMMAND "${CMAKE_COMMAND}" -E rm -rf "${ALONGSIDE_DEV_PKI_DIR}"
  COMMAND "${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh" dev-fleet "${ALONGSIDE_DEV_PKI_DIR}"
  DEPENDS "${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh"
  COMMENT "Making the development PKI in ${ALONGSIDE_DEV_PKI_DIR}"
  VERBATIM)
add_custom_target(alongside_dev_pki ALL DEPENDS "${ALONGSIDE_DEV_PKI_DIR}/identity_ca.pem")

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)

if(ALONGSIDE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
