# alongside::ais: the plain mirrors of the wire types (messages.h), the one place where AIS
# units become SI / NED (units.h, position_fix.h), field validation with typed errors
# (validate.h, result.h) and WGS84 <-> local NED through GeographicLib (local_ned_frame.h).
# Eigen and GeographicLib only: no DDS, Protobuf or logging.

# Debian's libgeographiclib-dev ships a library and headers but no CMake package config (only
# a FindGeographicLib.cmake outside the module path), so find the two directly.
find_path(ALONGSIDE_GEOGRAPHICLIB_INCLUDE_DIR GeographicLib/LocalCartesian.hpp)
find_library(ALONGSIDE_GEOGRAPHICLIB_LIBRARY NAMES GeographicLib)
if(NOT ALONGSIDE_GEOGRAPHICLIB_INCLUDE_DIR OR NOT ALONGSIDE_GEOGRAPHICLIB_LIBRARY)
  message(FATAL_ERROR "GeographicLib not found: install the Debian package "
                      "libgeographiclib-dev (deploy/install-deps.sh)")
endif()
if(NOT TARGET GeographicLib::GeographicLib)
  add_library(GeographicLib::GeographicLib UNKNOWN IMPORTED)
  set_target_properties(GeographicLib::GeographicLib PROPERTIES
    IMPORTED_LOCATION "${ALONGSIDE_GEOGRAPHICLIB_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${ALONGSIDE_GEOGRAPHICLIB_INCLUDE_DIR}")
endif()

add_library(alongside_ais
  local_ned_frame.cc
  position_fix.cc
  validate.cc
)
add_library(alongside::ais ALIAS alongside_ais)
target_include_directories(alongside_ais PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
# GeographicLib is PUBLIC: local_ned_frame.h holds a GeographicLib::LocalCartesian.
target_link_libraries(alongside_ais PUBLIC Eigen3::Eigen GeographicLib::GeographicLib)
alongside_target_options(alongside_ais)
