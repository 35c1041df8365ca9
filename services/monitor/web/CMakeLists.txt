# alongside_console_assets: the fleet console's static site (docs/console.md), assembled in the
# build tree:
#   ${CMAKE_CURRENT_BINARY_DIR}/site/{index.html, console.js, units.js, console.css,
#                                     vendor/uPlot.iife.min.js, vendor/uPlot.min.css}
# uPlot comes from npm at build time: `npm ci` runs on a copy of package.json and
# package-lock.json in the build tree (never in the source tree, nothing from npm is committed),
# preferring npm's cache so that a machine that has installed once builds offline. Re-runs when
# the lock or a page source changes. The site directory is handed to the parent scope as
# ALONGSIDE_CONSOLE_SITE_DIR (and as the SITE_DIR property of the target).

find_program(ALONGSIDE_NPM_EXECUTABLE npm)
if(NOT ALONGSIDE_NPM_EXECUTABLE)
  message(FATAL_ERROR
    "npm not found: the fleet console (services/monitor/web) needs node and npm at build time "
    "to fetch uPlot (Debian: apt-get install nodejs npm; or set ALONGSIDE_NPM_EXECUTABLE)")
endif()

set(_console_sources index.html console.js units.js console.css)
set(_npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(_site_dir ${CMAKE_CURRENT_BINARY_DIR}/site)
set(_npm_stamp ${_npm_dir}/npm-ci.stamp)
set(_site_stamp ${CMAKE_CURRENT_BINARY_DIR}/site.stamp)
file(MAKE_DIRECTORY ${_npm_dir})

# npm ci in the build tree: node_modules/ is wiped and installed exactly as the lock says.
add_custom_command(
  OUTPUT ${_npm_stamp}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${_npm_dir}
  COMMAND ${ALONGSIDE_NPM_EXECUTABLE} ci --prefer-offline --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${_npm_stamp}
  WORKING_DIRECTORY ${_npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "Fleet console: npm ci (uPlot) in ${_npm_dir}"
  VERBATIM)

set(_site_files)
foreach(_f IN LISTS _console_sources)
  list(APPEND _site_files ${_site_dir}/${_f})
endforeach()
list(APPEND _site_files ${_site_dir}/vendor/uPlot.iife.min.js ${_site_dir}/vendor/uPlot.min.css)

set(_source_paths)
foreach(_f IN LISTS _console_sources)
  list(APPEND _source_paths ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
endforeach()

add_custom_command(
  OUTPUT ${_site_stamp} ${_site_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_site_dir}/vendor
  COMMAND ${CMAKE_COMMAND} -E copy ${_source_paths} ${_site_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${_npm_dir}/node_modules/uplot/dist/uPlot.iife.min.js
          ${_npm_dir}/node_modules/uplot/dist/uPlot.min.css ${_site_dir}/vendor
  COMMAND ${CMAKE_COMMAND} -E touch ${_site_stamp}
  DEPENDS ${_source_paths} ${_npm_stamp}
  COMMENT "Fleet console: assembling ${_site_dir}"
  VERBATIM)

add_custom_target(alongside_console_assets ALL DEPENDS ${_site_stamp})
set_target_properties(alongside_console_assets PROPERTIES SITE_DIR ${_site_dir})
set(ALONGSIDE_CONSOLE_SITE_DIR ${_site_dir} PARENT_SCOPE)

# The page's units and geodesy (units.js) have node unit tests, test/units.test.mjs
# (`node --test services/monitor/web/test/units.test.mjs`); CTest registers them in tests/
# (console_units), since services/ is configured before enable_testing().
