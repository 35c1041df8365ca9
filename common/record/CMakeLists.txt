# alongside::record (issue 8): the Protobuf side of recording and replay.
#   topic_codec.h  the six Alongside topics, their schemas (idl/alongside.proto) and the
#                  lossless dds <-> proto conversions
#   foxglove.h     Foxglove LocationFix / SceneUpdate builders for the recorder's views
#   voyage.h       record::Voyage and read_voyage() (an MCAP log -> typed samples)
#   csv.h          write_csv(): every Protobuf channel of a log to CSV, by reflection
# topic_codec.cc includes services/common/fleet.h for the DDS topic names (one definition).
add_library(alongside_record
  topic_codec.cc
  topic_codec.h
  foxglove.cc
  foxglove.h
  voyage.cc
  voyage.h
  csv.cc
  csv.h
)
add_library(alongside::record ALIAS alongside_record)
target_include_directories(alongside_record PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
# read_voyage() and write_csv() read MCAP through alongside::mcap (common/mcap).
target_link_libraries(alongside_record
  PUBLIC alongside::proto alongside::mcap alongside::dds alongside::ais protobuf::libprotobuf
  PRIVATE alongside::service_common)
alongside_target_options(alongside_record)
