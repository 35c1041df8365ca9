# alongside::nmea: AIS over NMEA 0183 (issue 7, item 1; docs/nmea.md): AIVDM / AIVDO sentences
# in (parse, assemble, decode, count rejects) and out (encode), and quantize(). Depends on
# alongside::ais only: no DDS, no logging.
add_library(alongside_nmea
  ais_time.cc
  decode.cc
  encode.cc
  sentence.cc
)
add_library(alongside::nmea ALIAS alongside_nmea)
target_include_directories(alongside_nmea PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_nmea PUBLIC alongside::ais)
alongside_target_options(alongside_nmea)
