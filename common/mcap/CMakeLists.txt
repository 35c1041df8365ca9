# alongside::mcap: MCAP writer, rotating writer and crash-tolerant reader (issue 8; mcap.h).
# Written here because Debian 12 packages no MCAP library; zlib (CRC-32) and libzstd (chunk
# compression) from Debian.
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ALONGSIDE_ZSTD REQUIRED IMPORTED_TARGET libzstd)

add_library(alongside_mcap
  mcap.h
  records.cc
  records.h
  reader.cc
  writer.cc
)
add_library(alongside::mcap ALIAS alongside_mcap)
target_include_directories(alongside_mcap PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_mcap PRIVATE ZLIB::ZLIB PkgConfig::ALONGSIDE_ZSTD)
alongside_target_options(alongside_mcap)
