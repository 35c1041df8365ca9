#pragma once
// A scratch directory per test and a helper that writes Alongside topics to an MCAP log the
// way alongside-record does (schema = descriptor_set, channel topic = DDS topic, metadata
// schema_version).

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "common/dds/adapter.h"
#include "common/mcap/mcap.h"
#include "common/record/topic_codec.h"

namespace alongside::record::test {

class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("alongside_record_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Declares every Alongside topic on a writer (any with add_schema / add_channel).
template <typename W>
std::map<Topic, std::uint16_t> declare_topics(W& w, int schema_version = kSchemaVersion) {
  std::map<Topic, std::uint16_t> ids;
  for (const TopicInfo& t : topics()) {
    const std::uint16_t schema = w.add_schema(t.proto_name, "protobuf", descriptor_set(t.topic));
    ids[t.topic] =
        w.add_channel(schema, t.dds_topic, "protobuf",
                      {{std::string(kSchemaVersionKey), std::to_string(schema_version)}});
  }
  return ids;
}

}  // namespace alongside::record::test
