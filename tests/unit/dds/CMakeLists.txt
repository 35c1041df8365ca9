# Serialization round trips through each generated PubSubType (no network) and the adapter.
alongside_add_gtest(dds_test
  SOURCES dds_test.cc
  LIBS alongside::dds
  LABELS unit)
