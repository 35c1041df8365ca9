# alongside::monitor_core: per-topic acceptance and counts, the fleet table, link health, the
# monitor's own formation measurement, CPA/TCPA, the alarm book, and the JSON Lines / terminal /
# console JSON renderings (no DDS, no HTTP, no logging).
find_package(fmt REQUIRED)
add_library(alongside_monitor_core monitor_core.cc alarm_book.cc cpa.cc web_json.cc)
add_library(alongside::monitor_core ALIAS alongside_monitor_core)
target_include_directories(alongside_monitor_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_monitor_core PUBLIC alongside::control alongside::model alongside::ais
                                             PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
alongside_target_options(alongside_monitor_core)

# alongside::operator_command: the console's operator commands (body -> StationSetpoint), alarm
# acknowledgements and the operator token (no HTTP, no DDS, no logging).
add_library(alongside_operator_command operator_command.cc)
add_library(alongside::operator_command ALIAS alongside_operator_command)
target_include_directories(alongside_operator_command PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_operator_command PUBLIC alongside::ais alongside::control
                                                 PRIVATE nlohmann_json::nlohmann_json)
alongside_target_options(alongside_operator_command)

# alongside::monitor_web: the console's HTTP + SSE server on Debian's cpp-httplib (no DDS). The
# pkg-config flags (CPPHTTPLIB_OPENSSL_SUPPORT, ...) must match the compiled libcpp-httplib, so
# everything that includes httplib.h links PkgConfig::CPP_HTTPLIB (GLOBAL: the tests do too).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib>=0.11)
add_library(alongside_monitor_web web_server.cc)
add_library(alongside::monitor_web ALIAS alongside_monitor_web)
target_include_directories(alongside_monitor_web PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_monitor_web
  PRIVATE alongside::operator_command PkgConfig::CPP_HTTPLIB spdlog::spdlog
          nlohmann_json::nlohmann_json)
alongside_target_options(alongside_monitor_web)

# The console's static site (services/monitor/web: index.html, console.js, uPlot from npm),
# assembled in ALONGSIDE_CONSOLE_SITE_DIR by alongside_console_assets.
add_subdirectory(web)
include(GNUInstallDirs)
set(ALONGSIDE_CONSOLE_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/alongside/console)

# alongside-monitor: subscribes to all six topics, writes a JSON Lines status stream and a live
# terminal summary, serves the fleet console and publishes the operator's StationSetpoints.
add_executable(alongside-monitor main.cc)
target_link_libraries(alongside-monitor PRIVATE
  alongside::monitor_core alongside::monitor_web alongside::operator_command alongside::sim
  alongside::config alongside::ais alongside::dds alongside::dds_runtime alongside::scaled_clock
  alongside::service_common alongside::security spdlog::spdlog CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt)
# Fallback profiles file when neither --profiles nor FASTDDS_DEFAULT_PROFILES_FILE is given;
# the default --web-root: the build tree's site, else the installed one.
target_compile_definitions(alongside-monitor PRIVATE
  ALONGSIDE_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
  ALONGSIDE_BUILD_WEB_ROOT="${ALONGSIDE_CONSOLE_SITE_DIR}"
  ALONGSIDE_INSTALLED_WEB_ROOT="${CMAKE_INSTALL_PREFIX}/${ALONGSIDE_CONSOLE_INSTALL_DIR}"
  ALONGSIDE_VERSION="${PROJECT_VERSION}")
add_dependencies(alongside-monitor alongside_console_assets)
alongside_target_options(alongside-monitor)
install(TARGETS alongside-monitor RUNTIME DESTINATION bin)
install(DIRECTORY ${ALONGSIDE_CONSOLE_SITE_DIR}/ DESTINATION ${ALONGSIDE_CONSOLE_INSTALL_DIR})
