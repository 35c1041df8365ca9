// alongside::mcap (common/mcap/mcap.h): round trip of every record kind, the byte layout of
// https://mcap.dev/spec checked by hand, truncation at every byte, a flipped byte, foreign
// files, SIGKILL of a writing child, ENOSPC / EFBIG, rotation, recover().
#include "common/mcap/mcap.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace alongside::mcap {
namespace {

namespace fs = std::filesystem;

/// A directory of this test process, removed when it exits (forked children _exit and leave
/// it alone).
const fs::path& temp_dir() {
  struct Dir {
    fs::path path =
        fs::path(::testing::TempDir()) / ("alongside_mcap_test_" + std::to_string(::getpid()));
    Dir() { fs::create_directories(path); }
    ~Dir() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

std::string temp_path(const std::string& name) { return (temp_dir() / name).string(); }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t le(std::string_view b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}

struct Message {
  std::uint16_t channel_id;
  std::uint32_t sequence;
  std::uint64_t log_time_ns, publish_time_ns;
  std::string data;
  std::uint64_t offset;
  bool operator==(const Message& o) const {
    return channel_id == o.channel_id && sequence == o.sequence && log_time_ns == o.log_time_ns &&
           publish_time_ns == o.publish_time_ns && data == o.data;
  }
};

struct Everything {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<Message> messages;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  ReadResult result;
};

Everything read_all(const std::string& path) {
  Everything e;
  Reader reader(path);
  Handlers h;
  h.on_schema = [&](const Schema& s) { e.schemas.push_back(s); };
  h.on_channel = [&](const Channel& c) { e.channels.push_back(c); };
  h.on_message = [&](const MessageView& m) {
    e.messages.push_back({m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns,
                          std::string(m.data), m.offset});
  };
  h.on_metadata = [&](std::string_view name, const std::map<std::string, std::string>& kv) {
    e.metadata.emplace_back(std::string(name), kv);
  };
  e.result = reader.read(h);
  return e;
}

std::string problems_text(const ReadResult& r) {
  std::string s;
  for (const auto& p : r.problems) s += "  @" + std::to_string(p.offset) + " " + p.reason + "\n";
  return s;
}

std::string payload(std::uint32_t i) {
  return "payload #" + std::to_string(i) + std::string(i % 7, 'x');
}

/// A small log: 2 schemas, 3 channels (one without schema), metadata, n messages over
/// chunks of chunk_bytes. Returns the messages written.
std::vector<Message> write_sample(const std::string& path, Compression c, std::uint32_t n,
                                  std::uint64_t chunk_bytes) {
  WriterOptions o;
  o.compression = c;
  o.chunk_bytes = chunk_bytes;
  Writer w(path, o);
  const auto s1 =
      w.add_schema("alongside.v1.PositionReport", "protobuf", std::string("\x0a\x01\x00zz", 5));
  const auto s2 = w.add_schema("foxglove.LocationFix", "protobuf", "descriptor-bytes");
  const auto c1 = w.add_channel(s1, "alongside/position_report", "protobuf",
                                {{"schema_version", "1"}, {"dds_topic", "PositionReport"}});
  const auto c2 = w.add_channel(s2, "/fleet/location", "protobuf", {});
  const auto c3 = w.add_channel(0, "/raw", "application/octet-stream", {{"k", "v"}});
  w.add_metadata("alongside.fleet", {{"time_scale", "1"}, {"origin_lat_deg", "59.4"}});
  std::vector<Message> out;
  const std::uint16_t ids[3] = {c1, c2, c3};
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint16_t ch = ids[i % 3];
    // Log times not monotonic across channels: chunk start/end are min/max.
    const std::uint64_t t = 1'000'000'000ULL + i * 1'000'000ULL - (i % 3 == 1 ? 500'000 : 0);
    out.push_back({ch, i, t, t - 42, payload(i), 0});
    w.write(ch, i, t, t - 42, out.back().data);
  }
  w.add_metadata("alongside.notes", {{"end", "yes"}});
  w.close();
  return out;
}

std::string compression_name(const ::testing::TestParamInfo<Compression>& info) {
  return info.param == Compression::kZstd ? "Zstd" : "None";
}

class McapRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(McapRoundTrip, EveryRecordKindComesBackAndTheSummaryCounts) {
  const std::string path = temp_path("roundtrip.mcap");
  const auto written = write_sample(path, GetParam(), 500, 2048);
  const Everything e = read_all(path);
  EXPECT_TRUE(e.result.complete) << problems_text(e.result);
  EXPECT_TRUE(e.result.problems.empty()) << problems_text(e.result);
  ASSERT_EQ(e.schemas.size(), 2U);
  EXPECT_EQ(e.schemas[0].id, 1);
  EXPECT_EQ(e.schemas[0].name, "alongside.v1.PositionReport");
  EXPECT_EQ(e.schemas[0].encoding, "protobuf");
  EXPECT_EQ(e.schemas[0].data, std::string("\x0a\x01\x00zz", 5));
  EXPECT_EQ(e.schemas[1].id, 2);
  ASSERT_EQ(e.channels.size(), 3U);
  EXPECT_EQ(e.channels[0].topic, "alongside/position_report");
  EXPECT_EQ(e.channels[0].schema_id, 1);
  EXPECT_EQ(e.channels[0].metadata.at("schema_version"), "1");
  EXPECT_EQ(e.channels[2].schema_id, 0);
  EXPECT_EQ(e.channels[2].message_encoding, "application/octet-stream");
  ASSERT_EQ(e.metadata.size(), 2U);
  EXPECT_EQ(e.metadata[0].first, "alongside.fleet");
  EXPECT_EQ(e.metadata[0].second.at("origin_lat_deg"), "59.4");
  EXPECT_EQ(e.metadata[1].first, "alongside.notes");
  ASSERT_EQ(e.messages.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) EXPECT_EQ(e.messages[i], written[i]) << i;
  EXPECT_EQ(e.result.messages, 500U);
  EXPECT_GT(e.result.chunks, 3U);
  ASSERT_TRUE(e.result.statistics.has_value());
  const Statistics& s = *e.result.statistics;
  EXPECT_EQ(s.message_count, 500U);
  EXPECT_EQ(s.schema_count, 2);
  EXPECT_EQ(s.channel_count, 3U);
  EXPECT_EQ(s.metadata_count, 2U);
  EXPECT_EQ(s.attachment_count, 0U);
  EXPECT_EQ(s.chunk_count, e.result.chunks);
  EXPECT_EQ(s.message_start_time, 1'000'000'000ULL);
  std::uint64_t last = 0;
  for (const auto& m : written) last = std::max(last, m.log_time_ns);
  EXPECT_EQ(s.message_end_time, last);
  EXPECT_EQ(s.channel_message_counts.at(1), 167U);
  EXPECT_EQ(s.channel_message_counts.at(2), 167U);
  EXPECT_EQ(s.channel_message_counts.at(3), 166U);
  EXPECT_EQ(e.result.library, "alongside");
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapRoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd),
                         compression_name);

TEST(McapWriter, CountsBytesAndMessagesOnDiskAndPending) {
  const std::string path = temp_path("counts.mcap");
  WriterOptions o;
  o.chunk_bytes = 1 << 20;
  Writer w(path, o);
  const auto ch = w.add_channel(0, "/t", "raw", {});
  for (std::uint32_t i = 0; i < 10; ++i) w.write(ch, i, i, i, "abc");
  EXPECT_EQ(w.messages_pending(), 10U);
  EXPECT_EQ(w.messages_written(), 0U);
  EXPECT_EQ(w.bytes_written(), fs::file_size(path));
  w.flush();
  EXPECT_EQ(w.messages_pending(), 0U);
  EXPECT_EQ(w.messages_written(), 10U);
  EXPECT_EQ(w.bytes_written(), fs::file_size(path));
  w.close();
  w.close();  // idempotent
  EXPECT_EQ(w.bytes_written(), fs::file_size(path));
  EXPECT_THROW(w.write(ch, 0, 0, 0, "x"), std::logic_error);
}

TEST(McapWriter, FsyncOptionWritesTheSameCompleteFile) {
  const std::string a = temp_path("nofsync.mcap"), b = temp_path("fsync.mcap");
  for (const auto& [path, fsync] : {std::pair{a, false}, std::pair{b, true}}) {
    WriterOptions o;
    o.fsync = fsync;
    o.chunk_bytes = 100;
    Writer w(path, o);
    const auto ch = w.add_channel(0, "/t", "raw", {});
    w.add_metadata("m", {});
    for (std::uint32_t i = 0; i < 50; ++i) w.write(ch, i, i, i, payload(i));
    w.close();
  }
  EXPECT_EQ(slurp(a), slurp(b));
  EXPECT_TRUE(read_all(b).result.complete);
}

TEST(McapRotatingWriter, RefusesWritesAfterClose) {
  RotatingWriter w(temp_path("rot_closed"), {}, 0, 0);
  const auto ch = w.add_channel(0, "/t", "raw", {});
  w.write(ch, 0, 0, 0, "x");
  w.close();
  w.close();  // idempotent
  EXPECT_THROW(w.write(ch, 1, 1, 1, "y"), std::logic_error);
  EXPECT_EQ(w.files().size(), 1U);
  EXPECT_EQ(w.messages_written(), 1U);
}

TEST(McapWriter, RejectsUnknownIds) {
  Writer w(temp_path("ids.mcap"), {});
  EXPECT_THROW(w.add_channel(7, "/t", "raw", {}), std::invalid_argument);
  EXPECT_THROW(w.write(3, 0, 0, 0, "x"), std::invalid_argument);
  const auto s = w.add_schema("a", "protobuf", "x");
  EXPECT_NO_THROW(w.add_schema(Schema{s, "a", "protobuf", "x"}));  // same content: no-op
  EXPECT_THROW(w.add_schema(Schema{s, "b", "protobuf", "x"}), std::invalid_argument);
}

// The layout of https://mcap.dev/spec, checked byte by byte on an uncompressed file.
TEST(McapLayout, MatchesTheSpecByHand) {
  const std::string path = temp_path("layout.mcap");
  WriterOptions o;
  o.compression = Compression::kNone;
  o.profile = "";
  o.library = "lib";
  {
    Writer w(path, o);
    const auto s = w.add_schema("S", "protobuf", "D");
    const auto c = w.add_channel(s, "/t", "protobuf", {});
    w.write(c, 7, 100, 90, "hello");
    w.close();
  }
  const std::string b = slurp(path);
  ASSERT_GT(b.size(), 100U);
  // Magic at both ends.
  EXPECT_EQ(b.substr(0, 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(b.substr(b.size() - 8), std::string("\x89MCAP0\r\n", 8));
  // Header: opcode 0x01, length = 4 + 0 (profile) + 4 + 3 ("lib").
  EXPECT_EQ(b[8], 0x01);
  EXPECT_EQ(le(b, 9, 8), 11U);
  EXPECT_EQ(le(b, 17, 4), 0U);
  EXPECT_EQ(le(b, 21, 4), 3U);
  EXPECT_EQ(b.substr(25, 3), "lib");
  // Standalone Schema: id 1, name "S", encoding "protobuf", data "D".
  std::size_t at = 28;
  EXPECT_EQ(b[at], 0x03);
  EXPECT_EQ(le(b, at + 1, 8), 2U + 5 + 12 + 5);
  EXPECT_EQ(le(b, at + 9, 2), 1U);
  at += 9 + le(b, at + 1, 8);
  // Channel.
  EXPECT_EQ(b[at], 0x04);
  EXPECT_EQ(le(b, at + 9, 2), 1U);   // id
  EXPECT_EQ(le(b, at + 11, 2), 1U);  // schema_id
  at += 9 + le(b, at + 1, 8);
  // Chunk: start 100, end 100, uncompressed size, crc, compression "", records.
  const std::size_t chunk_at = at;
  ASSERT_EQ(b[at], 0x06);
  EXPECT_EQ(le(b, at + 9, 8), 100U);
  EXPECT_EQ(le(b, at + 17, 8), 100U);
  const std::uint64_t usize = le(b, at + 25, 8);
  EXPECT_EQ(usize, 9U + 22 + 5);  // one Message record
  const auto ucrc = static_cast<std::uint32_t>(le(b, at + 33, 4));
  EXPECT_EQ(le(b, at + 37, 4), 0U);  // compression ""
  EXPECT_EQ(le(b, at + 41, 8), usize);
  const std::string records = b.substr(at + 49, usize);
  EXPECT_EQ(crc32(records), ucrc);
  EXPECT_EQ(records[0], 0x05);          // Message
  EXPECT_EQ(le(records, 9, 2), 1U);     // channel
  EXPECT_EQ(le(records, 11, 4), 7U);    // sequence
  EXPECT_EQ(le(records, 15, 8), 100U);  // log_time
  EXPECT_EQ(le(records, 23, 8), 90U);   // publish_time
  EXPECT_EQ(records.substr(31), "hello");
  at += 9 + le(b, at + 1, 8);
  // Message Index right after the chunk: channel 1, one (log_time, offset 0) entry.
  EXPECT_EQ(b[at], 0x07);
  EXPECT_EQ(le(b, at + 9, 2), 1U);
  EXPECT_EQ(le(b, at + 11, 4), 16U);
  EXPECT_EQ(le(b, at + 15, 8), 100U);
  EXPECT_EQ(le(b, at + 23, 8), 0U);
  at += 9 + le(b, at + 1, 8);
  // Data End with the CRC of every byte before it.
  EXPECT_EQ(b[at], 0x0F);
  EXPECT_EQ(le(b, at + 1, 8), 4U);
  EXPECT_EQ(le(b, at + 9, 4), crc32(std::string_view(b).substr(0, at)));
  const std::size_t summary_start = at + 13;
  // Footer at end - 8 - 29: opcode 0x02, length 20.
  const std::size_t footer = b.size() - 8 - 29;
  EXPECT_EQ(b[footer], 0x02);
  EXPECT_EQ(le(b, footer + 1, 8), 20U);
  EXPECT_EQ(le(b, footer + 9, 8), summary_start);
  const std::uint64_t summary_offset_start = le(b, footer + 17, 8);
  EXPECT_EQ(b[summary_offset_start], 0x0E);
  EXPECT_EQ(le(b, footer + 25, 4),
            crc32(std::string_view(b).substr(summary_start, footer + 25 - summary_start)));
  // Summary: Schema, Channel, Statistics, Chunk Index (pointing at the chunk).
  EXPECT_EQ(b[summary_start], 0x03);
  std::size_t p = summary_start;
  std::vector<int> ops;
  while (p < summary_offset_start) {
    ops.push_back(b[p]);
    if (b[p] == 0x08) {
      EXPECT_EQ(le(b, p + 9 + 16, 8), chunk_at);
    }
    p += 9 + le(b, p + 1, 8);
  }
  EXPECT_EQ(ops, (std::vector<int>{0x03, 0x04, 0x0B, 0x08}));
  // Summary Offsets: one per group, group_opcode then start and length.
  std::vector<int> groups;
  for (p = summary_offset_start; p < footer; p += 9 + le(b, p + 1, 8)) {
    EXPECT_EQ(b[p], 0x0E);
    groups.push_back(b[p + 9]);
    EXPECT_EQ(b[le(b, p + 10, 8)], b[p + 9]);  // group_start holds a record of that opcode
  }
  EXPECT_EQ(groups, (std::vector<int>{0x03, 0x04, 0x0B, 0x08}));
}

// Chunk boundaries of a file: offset and end of each chunk record, from its messages' offsets.
std::vector<std::pair<std::uint64_t, std::uint64_t>> chunk_spans(const std::string& bytes,
                                                                 const Everything& e) {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> spans;
  for (const auto& m : e.messages) {
    if (spans.empty() || spans.back().first != m.offset) {
      spans.emplace_back(m.offset, m.offset + 9 + le(bytes, m.offset + 1, 8));
    }
  }
  return spans;
}

class McapTruncation : public ::testing::TestWithParam<Compression> {};

TEST_P(McapTruncation, AtEveryByteRecoversExactlyTheCompleteChunksAndNamesTheOffset) {
  const std::string path = temp_path("full.mcap");
  const auto written = write_sample(path, GetParam(), 40, 256);
  const std::string bytes = slurp(path);
  const Everything full = read_all(path);
  ASSERT_TRUE(full.result.complete) << problems_text(full.result);
  const auto spans = chunk_spans(bytes, full);
  ASSERT_GE(spans.size(), 3U);
  const std::uint64_t header_end = 8 + 9 + le(bytes, 9, 8);
  const std::string cut_path = temp_path("cut.mcap");
  for (std::size_t cut = 0; cut <= bytes.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
    spit(cut_path, std::string_view(bytes).substr(0, cut));
    if (cut < header_end) {
      EXPECT_THROW(Reader{cut_path}, FormatError);
      continue;
    }
    Everything e;
    ASSERT_NO_THROW(e = read_all(cut_path));
    std::size_t expected = 0;
    for (const auto& m : full.messages) {
      for (const auto& [start, end] : spans) {
        if (m.offset == start && end <= cut) ++expected;
      }
    }
    ASSERT_EQ(e.messages.size(), expected);
    for (std::size_t i = 0; i < expected; ++i) ASSERT_EQ(e.messages[i], written[i]);
    if (cut == bytes.size()) {
      EXPECT_TRUE(e.result.complete) << problems_text(e.result);
      continue;
    }
    EXPECT_FALSE(e.result.complete);
    ASSERT_FALSE(e.result.problems.empty());
    // The first problem names where the file stops being whole (the cut, or the torn record
    // that reaches past it) and that it ends there.
    const Problem& p = e.result.problems.front();
    EXPECT_LE(p.offset, cut);
    EXPECT_NE(p.reason.find("offset " + std::to_string(p.offset)), std::string::npos) << p.reason;
    const bool torn = p.reason.find("torn tail at offset") != std::string::npos &&
                      p.reason.find("file ends at " + std::to_string(cut)) != std::string::npos;
    const bool clean_end =
        p.offset == cut && p.reason.find("without a Footer") != std::string::npos;
    EXPECT_TRUE(torn || clean_end) << p.reason;
    EXPECT_LE(e.result.good_bytes, cut);
  }
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapTruncation,
                         ::testing::Values(Compression::kNone, Compression::kZstd),
                         compression_name);

class McapFlippedByte : public ::testing::TestWithParam<Compression> {};

TEST_P(McapFlippedByte, InAChunkSkipsThatChunkOnlyAndSaysWhere) {
  const std::string path = temp_path("flip.mcap");
  const auto written = write_sample(path, GetParam(), 60, 256);
  std::string bytes = slurp(path);
  const Everything full = read_all(path);
  const auto spans = chunk_spans(bytes, full);
  ASSERT_GE(spans.size(), 3U);
  const auto [start, end] = spans[1];
  // A byte in the middle of the chunk's records (past the 49 bytes of fixed fields).
  const std::size_t at = static_cast<std::size_t>(start + 49 + (end - start - 49) / 2);
  bytes[at] = static_cast<char>(bytes[at] ^ 0x5A);
  spit(path, bytes);
  const Everything e = read_all(path);
  EXPECT_FALSE(e.result.complete);
  std::vector<Message> expected;
  for (const auto& m : full.messages)
    if (m.offset != start) expected.push_back(m);
  EXPECT_EQ(e.messages, expected);
  EXPECT_EQ(e.result.chunks, spans.size() - 1);
  bool named = false;
  for (const auto& p : e.result.problems) {
    if (p.offset == start &&
        p.reason.find("Chunk at offset " + std::to_string(start)) != std::string::npos &&
        p.reason.find("skipped") != std::string::npos)
      named = true;
  }
  EXPECT_TRUE(named) << problems_text(e.result);
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapFlippedByte,
                         ::testing::Values(Compression::kNone, Compression::kZstd),
                         compression_name);

// Every byte of a small file is covered by a check: flipped anywhere, the file is refused
// (FormatError, in the magic or Header) or read without throwing and reported incomplete.
TEST_P(McapFlippedByte, AnywhereIsNoticedAndNeverThrowsPastTheHeader) {
  const std::string path = temp_path("flip_all.mcap");
  const auto written = write_sample(path, GetParam(), 12, 200);
  const std::string bytes = slurp(path);
  const std::string bad = temp_path("flip_one.mcap");
  for (std::size_t at = 0; at < bytes.size(); ++at) {
    SCOPED_TRACE("byte " + std::to_string(at) + " of " + std::to_string(bytes.size()));
    std::string b = bytes;
    b[at] = static_cast<char>(b[at] ^ 0x20);
    spit(bad, b);
    std::optional<Reader> r;
    try {
      r.emplace(bad);
    } catch (const FormatError& e) {
      EXPECT_LT(e.offset(), 8U + 9 + le(bytes, 9, 8));
      continue;
    }
    ReadResult res;
    ASSERT_NO_THROW(res = r->read({}));
    EXPECT_FALSE(res.complete);
    EXPECT_FALSE(res.problems.empty());
  }
}

TEST(McapForeign, FilesAreRefusedWithOffsetAndReason) {
  struct Case {
    std::string name, bytes, reason_part;
    std::uint64_t offset;
  };
  const std::vector<Case> cases = {
      {"png", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16),
       "not an MCAP file (magic 89 50 4e 47", 0},
      {"empty", "", "empty file", 0},
      {"text", "hello, world\nthis is text\n", "not an MCAP file", 0},
      {"short", std::string("\x89MC", 3), "truncated magic", 3},
      {"magic_only", std::string("\x89MCAP0\r\n", 8), "torn Header", 8},
      {"version", std::string("\x89MCAP1\r\n\x01", 9), "unsupported MCAP major version", 0},
      {"no_header", std::string("\x89MCAP0\r\n\x03\0\0\0\0\0\0\0\0", 17), "expected Header", 8},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = temp_path(c.name + ".bin");
    spit(path, c.bytes);
    try {
      Reader r(path);
      ADD_FAILURE() << "not refused";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.path(), path);
      EXPECT_EQ(e.offset(), c.offset);
      EXPECT_NE(e.reason().find(c.reason_part), std::string::npos) << e.reason();
      EXPECT_NE(std::string(e.what()).find("file=" + path), std::string::npos) << e.what();
    }
  }
  try {
    Reader r(temp_path("does_not_exist.mcap"));
    ADD_FAILURE() << "missing file not refused";
  } catch (const FormatError& e) {
    EXPECT_NE(e.reason().find("cannot open"), std::string::npos) << e.reason();
  }
}

TEST(McapReader, SkipsAnUnknownOpcodeAndNotesIt) {
  const std::string path = temp_path("unknown_op.mcap");
  const auto written = write_sample(path, Compression::kZstd, 30, 256);
  std::string bytes = slurp(path);
  const std::size_t header_end = 8 + 9 + le(bytes, 9, 8);
  std::string rec("\x42\x03\0\0\0\0\0\0\0abc", 12);
  bytes.insert(header_end, rec);
  spit(path, bytes);
  const Everything e = read_all(path);
  EXPECT_EQ(e.messages, written);   // every message still read
  EXPECT_FALSE(e.result.complete);  // offsets and the data CRC no longer match
  bool noted = false;
  for (const auto& p : e.result.problems)
    if (p.offset == header_end && p.reason.find("opcode 0x42") != std::string::npos) noted = true;
  EXPECT_TRUE(noted) << problems_text(e.result);
}

// A child writes continuously and reports through a pipe how many messages are on disk (in
// chunks) after each chunk; the parent SIGKILLs it at a random point and must recover at
// least every message the child had reported, in order and intact.
TEST(McapCrash, SigkillOfAWritingChildLosesNothingReportedAsFlushed) {
  std::mt19937 rng(std::random_device{}());
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const std::string path = temp_path("killed_" + std::to_string(round) + ".mcap");
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      try {
        WriterOptions o;
        o.chunk_bytes = 4096;
        o.compression = round % 2 == 0 ? Compression::kZstd : Compression::kNone;
        Writer w(path, o);
        const auto ch = w.add_channel(0, "/t", "raw", {});
        std::uint64_t reported = 0;
        for (std::uint32_t i = 0;; ++i) {
          w.write(ch, i, i, i, payload(i));
          if (w.messages_written() != reported) {
            reported = w.messages_written();
            if (::write(fds[1], &reported, sizeof reported) != sizeof reported) ::_exit(2);
          }
        }
      } catch (...) {
        ::_exit(3);
      }
    }
    ::close(fds[1]);
    std::uniform_int_distribution<std::uint64_t> when(200, 20000);
    const std::uint64_t kill_after = when(rng);
    std::uint64_t reported = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (reported < kill_after) {
      ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "child too slow";
      pollfd pfd{fds[0], POLLIN, 0};
      ASSERT_GT(::poll(&pfd, 1, 10000), 0) << "child silent";
      std::uint64_t v = 0;
      ASSERT_EQ(::read(fds[0], &v, sizeof v), static_cast<ssize_t>(sizeof v));
      reported = v;
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status));
    // Reports sent before death.
    std::uint64_t v = 0;
    while (::read(fds[0], &v, sizeof v) == static_cast<ssize_t>(sizeof v)) reported = v;
    ::close(fds[0]);
    const Everything e = read_all(path);
    EXPECT_FALSE(e.result.complete);
    ASSERT_FALSE(e.result.problems.empty());
    EXPECT_GE(e.messages.size(), reported);
    for (std::size_t i = 0; i < e.messages.size(); ++i) {
      ASSERT_EQ(e.messages[i].sequence, i);
      ASSERT_EQ(e.messages[i].data, payload(static_cast<std::uint32_t>(i)));
    }
    // recover() makes a complete file of the same messages.
    const std::string fixed = temp_path("recovered_" + std::to_string(round) + ".mcap");
    const ReadResult r = recover(path, fixed, {});
    EXPECT_EQ(r.messages, e.messages.size());
    const Everything f = read_all(fixed);
    EXPECT_TRUE(f.result.complete) << problems_text(f.result);
    EXPECT_EQ(f.messages, e.messages);
    EXPECT_EQ(f.channels, e.channels);
  }
}

TEST(McapDiskFull, DevFullIsAnIoErrorNamingTheFile) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  try {
    Writer w("/dev/full", {});
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(e.path(), "/dev/full");
    EXPECT_EQ(e.error_code().value(), ENOSPC);
    EXPECT_NE(std::string(e.what()).find("write failed file=/dev/full offset=0: No space left "
                                         "on device"),
              std::string::npos)
        << e.what();
  }
}

// The file-size limit (RLIMIT_FSIZE, EFBIG) stands in for a full disk part way through: the
// error names the file and the offset, the file keeps every complete chunk, the failed one is
// cut back off.
TEST(McapDiskFull, FileSizeLimitMidLogKeepsTheGoodPrefix) {
  const std::string path = temp_path("limited.mcap");
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{50000, 50000};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    std::string report;
    try {
      WriterOptions o;
      o.chunk_bytes = 3000;
      o.compression = Compression::kNone;
      Writer w(path, o);
      const auto ch = w.add_channel(0, "/t", "raw", {});
      try {
        for (std::uint32_t i = 0; i < 100000; ++i) w.write(ch, i, i, i, payload(i));
        report = "no error";
      } catch (const IoError& e) {
        report = std::string(e.what()) + "\n" + std::to_string(w.messages_written()) + "\n" +
                 std::to_string(w.bytes_written()) + "\n" + std::to_string(e.offset());
      }
    } catch (const std::exception& e) {
      report = std::string("other: ") + e.what();
    }
    (void)!::write(fds[1], report.data(), report.size());
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string report;
  char buf[512];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) report.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  std::istringstream in(report);
  std::string what, written, bytes, offset;
  std::getline(in, what);
  std::getline(in, written);
  std::getline(in, bytes);
  std::getline(in, offset);
  EXPECT_NE(what.find("write failed file=" + path + " offset=" + offset + ": File too large"),
            std::string::npos)
      << report;
  EXPECT_EQ(fs::file_size(path), std::stoull(bytes));  // torn write cut back off
  const Everything e = read_all(path);
  EXPECT_EQ(e.messages.size(), std::stoull(written));
  EXPECT_GT(e.messages.size(), 100U);
  ASSERT_FALSE(e.result.problems.empty());
  EXPECT_NE(e.result.problems.front().reason.find("without a Footer"), std::string::npos)
      << problems_text(e.result);
}

TEST(McapRotation, BySizeEveryFileStandsAloneAndStaysUnderTheLimit) {
  const std::string stem = temp_path("rot_size");
  const std::uint64_t max_bytes = 20000;
  WriterOptions o;
  o.chunk_bytes = 2000;
  o.compression = Compression::kNone;
  std::vector<std::string> files;
  {
    RotatingWriter w(stem, o, max_bytes, 0);
    const auto s = w.add_schema("S", "protobuf", "D");
    const auto c = w.add_channel(s, "/t", "protobuf", {{"a", "b"}});
    w.add_metadata("alongside.fleet", {{"k", "v"}});
    for (std::uint32_t i = 0; i < 2000; ++i) w.write(c, i, i * 1000ULL, i, payload(i));
    w.close();
    files = w.files();
    EXPECT_EQ(w.messages_written(), 2000U);
  }
  ASSERT_GE(files.size(), 3U);
  EXPECT_EQ(files[0], stem + "_000.mcap");
  EXPECT_EQ(files[1], stem + "_001.mcap");
  std::uint32_t next = 0;
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    const Everything e = read_all(f);
    EXPECT_TRUE(e.result.complete) << problems_text(e.result);
    ASSERT_EQ(e.schemas.size(), 1U);
    EXPECT_EQ(e.schemas[0].id, 1);
    ASSERT_EQ(e.channels.size(), 1U);
    EXPECT_EQ(e.channels[0].metadata.at("a"), "b");
    ASSERT_EQ(e.metadata.size(), 1U);
    EXPECT_EQ(e.metadata[0].first, "alongside.fleet");
    // Under the limit, and not far under it (rotation is not premature).
    EXPECT_LE(fs::file_size(f), max_bytes);
    if (f != files.back()) {
      EXPECT_GT(fs::file_size(f), max_bytes - 200);
    }
    for (const auto& m : e.messages) ASSERT_EQ(m.sequence, next++);
  }
  EXPECT_EQ(next, 2000U);
}

TEST(McapRotation, ByLogTimeDuration) {
  const std::string stem = temp_path("rot_time");
  const std::int64_t second = 1'000'000'000;
  std::vector<std::string> files;
  {
    RotatingWriter w(stem, {}, 0, second);
    const auto c = w.add_channel(0, "/t", "raw", {});
    for (std::uint32_t i = 0; i < 350; ++i)  // 10 ms apart: 3.5 s
      w.write(c, i, 5 * second + i * 10'000'000ULL, 0, payload(i));
    w.close();
    files = w.files();
  }
  ASSERT_EQ(files.size(), 4U);
  for (std::size_t k = 0; k < files.size(); ++k) {
    const Everything e = read_all(files[k]);
    EXPECT_TRUE(e.result.complete);
    ASSERT_FALSE(e.messages.empty());
    EXPECT_EQ(e.messages.front().log_time_ns, 5 * second + k * second);
    EXPECT_LT(e.messages.back().log_time_ns - e.messages.front().log_time_ns,
              static_cast<std::uint64_t>(second));
  }
}

TEST(McapRecover, TruncatedMidChunkGivesACompleteReReadableCopy) {
  const std::string path = temp_path("torn.mcap");
  write_sample(path, Compression::kZstd, 100, 512);
  const std::string bytes = slurp(path);
  const Everything full = read_all(path);
  const auto spans = chunk_spans(bytes, full);
  ASSERT_GE(spans.size(), 3U);
  const std::uint64_t cut = (spans[2].first + spans[2].second) / 2;
  spit(path, std::string_view(bytes).substr(0, cut));
  const Everything torn = read_all(path);
  const std::string out = temp_path("torn_recovered.mcap");
  const ReadResult r = recover(path, out, {});
  EXPECT_FALSE(r.complete);
  ASSERT_FALSE(r.problems.empty());
  EXPECT_NE(r.problems.front().reason.find("torn tail at offset " + std::to_string(spans[2].first)),
            std::string::npos)
      << problems_text(r);
  const Everything fixed = read_all(out);
  EXPECT_TRUE(fixed.result.complete) << problems_text(fixed.result);
  EXPECT_EQ(fixed.schemas, full.schemas);
  EXPECT_EQ(fixed.channels, full.channels);
  ASSERT_EQ(fixed.metadata.size(), 1U);  // the second metadata record was after the cut
  EXPECT_EQ(fixed.messages, torn.messages);
  std::size_t in_first_two = 0;
  for (const auto& m : full.messages)
    if (m.offset == spans[0].first || m.offset == spans[1].first) ++in_first_two;
  EXPECT_EQ(fixed.messages.size(), in_first_two);
  ASSERT_TRUE(fixed.result.statistics.has_value());
  EXPECT_EQ(fixed.result.statistics->message_count, torn.messages.size());
}

}  // namespace
}  // namespace alongside::mcap
