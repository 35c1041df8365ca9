# tests/unit/record (issue 8): common/record (topic codecs, Foxglove builders, read_voyage,
# write_csv). The log-reading tests write their MCAP files with alongside::mcap's Writer.
alongside_add_gtest(record_test
  SOURCES topic_codec_test.cc foxglove_test.cc voyage_test.cc csv_test.cc
  LIBS alongside::record alongside::mcap alongside::service_common
  LABELS unit)
