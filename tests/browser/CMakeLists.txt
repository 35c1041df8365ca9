# Browser tests of the fleet console (issue 6, docs/console.md "Browser tests and load"):
# Node scripts driving headless Debian chromium through playwright-core against a real
# deployment (leader, vessel, follower, monitor; alongside-traffic where needed) on a claimed
# DDS domain. playwright-core comes from npm at build time: `npm ci` on a copy of package.json
# and package-lock.json in the build tree (node_modules is never committed). Without chromium
# the tests are skipped (exit 77, SKIP_RETURN_CODE); without node or npm they are not added.

# alongside-traffic's own tests (unit and process), kept with the service in
# services/traffic/test and added here, where alongside_add_gtest is defined.
add_subdirectory(${PROJECT_SOURCE_DIR}/services/traffic/test ${CMAKE_CURRENT_BINARY_DIR}/traffic)

find_program(ALONGSIDE_NODE_EXECUTABLE node)
find_program(ALONGSIDE_NPM_EXECUTABLE npm)
find_program(ALONGSIDE_CHROMIUM_EXECUTABLE NAMES chromium chromium-browser PATHS /usr/bin)
if(NOT ALONGSIDE_NODE_EXECUTABLE OR NOT ALONGSIDE_NPM_EXECUTABLE)
  message(WARNING "node or npm not found: the browser tests (tests/browser) are not added "
                  "(Debian: apt-get install nodejs npm)")
  return()
endif()
if(ALONGSIDE_CHROMIUM_EXECUTABLE)
  set(_chromium ${ALONGSIDE_CHROMIUM_EXECUTABLE})
else()
  set(_chromium /usr/bin/chromium)  # absent: the tests exit 77 and CTest reports them skipped
  message(STATUS "chromium not found: the browser tests will be skipped")
endif()

set(ALONGSIDE_BROWSER_NPM_DIR ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(ALONGSIDE_BROWSER_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
set(_npm_stamp ${ALONGSIDE_BROWSER_NPM_DIR}/npm-ci.stamp)
file(MAKE_DIRECTORY ${ALONGSIDE_BROWSER_NPM_DIR})
add_custom_command(
  OUTPUT ${_npm_stamp}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${ALONGSIDE_BROWSER_NPM_DIR}
  COMMAND ${ALONGSIDE_NPM_EXECUTABLE} ci --prefer-offline --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${_npm_stamp}
  WORKING_DIRECTORY ${ALONGSIDE_BROWSER_NPM_DIR}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "Browser tests: npm ci (playwright-core) in ${ALONGSIDE_BROWSER_NPM_DIR}"
  VERBATIM)
# Everything a browser test or the load measurement starts.
add_custom_target(alongside_browser_tests ALL DEPENDS ${_npm_stamp})
add_dependencies(alongside_browser_tests alongside-leader alongside-vessel alongside-follower
  alongside-monitor alongside-traffic)

# What the scripts are told (tests/browser/harness.mjs); shared with tests/bench/console_load.
set(ALONGSIDE_BROWSER_ENV
  "ALONGSIDE_BIN_DIR=${PROJECT_BINARY_DIR}/services"
  "ALONGSIDE_PROFILES_FILE=${PROJECT_SOURCE_DIR}/deploy/qos/alongside_profiles.xml"
  "ALONGSIDE_NODE_MODULES=${ALONGSIDE_BROWSER_NPM_DIR}"
  "ALONGSIDE_CHROMIUM=${_chromium}"
  "ALONGSIDE_BROWSER_OUT=${ALONGSIDE_BROWSER_OUT}"
  "ALONGSIDE_INSECURE=1"
  CACHE INTERNAL "environment of the browser tests and the console load measurement")
set(ALONGSIDE_BROWSER_HARNESS_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL
  "directory of tests/browser/harness.mjs")

# alongside_browser_test(<name> <script> <timeout_s>): one script, one CTest test. RUN_SERIAL
# and the whole-fleet lock: four to five processes at time scale 10 plus chromium on two cores.
function(alongside_browser_test name script timeout_s)
  add_test(NAME ${name}
    COMMAND ${ALONGSIDE_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${script})
  set_tests_properties(${name} PROPERTIES
    LABELS browser
    RUN_SERIAL TRUE
    RESOURCE_LOCK alongside_whole_fleet
    TIMEOUT ${timeout_s}
    SKIP_RETURN_CODE 77
    ENVIRONMENT "${ALONGSIDE_BROWSER_ENV}")
endfunction()

# Each script has its own deadline, shorter than its TIMEOUT, so that its clean-up runs.
alongside_browser_test(browser_console_ships console_ships.test.mjs 200)
alongside_browser_test(browser_console_alarm console_alarm.test.mjs 150)
alongside_browser_test(browser_console_setpoint console_setpoint.test.mjs 270)
alongside_browser_test(browser_console_readonly console_readonly.test.mjs 150)
alongside_browser_test(browser_console_security console_security.test.mjs 200)
