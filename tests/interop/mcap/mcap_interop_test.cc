// MCAP interop (issue 8, "an independent reader agrees"): logs written by alongside::mcap with
// a Protobuf test schema (every scalar kind, enums, nested, repeated, map, optional, an
// imported Timestamp) are read by Foxglove's @mcap/core + protobufjs in Node
// (check_mcap.mjs), and every field of every message is compared with what was written.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/mcap/mcap.h"
#include "interop_test.pb.h"

namespace alongside::mcap {
namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;
using nlohmann::json;
using v1 = ::alongside::interop::v1::AllKinds;

/// A directory of this test process, removed when it exits (forked children _exit and leave
/// it alone).
const fs::path& temp_dir() {
  struct Dir {
    fs::path path =
        fs::path(::testing::TempDir()) / ("alongside_mcap_interop_" + std::to_string(::getpid()));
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

/// A serialized FileDescriptorSet of d's file and everything it imports, dependencies first.
std::string descriptor_set(const pb::Descriptor* d) {
  pb::FileDescriptorSet set;
  std::set<std::string> seen;
  auto add = [&](auto&& self, const pb::FileDescriptor* f) -> void {
    if (!seen.insert(f->name()).second) return;
    for (int i = 0; i < f->dependency_count(); ++i) self(self, f->dependency(i));
    f->CopyTo(set.add_file());
  };
  add(add, d->file());
  return set.SerializeAsString();
}

struct NodeRun {
  int exit_code = -1;
  json out;
  std::string raw;
};

NodeRun run_checker(const std::string& log, const std::string& extra = "") {
  NodeRun r;
  const std::string cmd =
      std::string("'") + ALONGSIDE_NODE + "' '" + ALONGSIDE_CHECK_MCAP + "' '" + log + "' " + extra;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.raw.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = json::parse(r.raw, nullptr, false);
  return r;
}

std::string base64_decode(const std::string& in) {
  static const std::string chars =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  int val = 0, bits = -8;
  for (char c : in) {
    if (c == '=') break;
    const auto pos = chars.find(c);
    if (pos == std::string::npos) continue;
    val = (val << 6) + static_cast<int>(pos);
    bits += 6;
    if (bits >= 0) {
      out.push_back(static_cast<char>((val >> bits) & 0xFF));
      bits -= 8;
    }
  }
  return out;
}

void expect_number(const json& j, double want, const std::string& path) {
  if (std::isnan(want)) {
    EXPECT_EQ(j, "NaN") << path;
  } else if (std::isinf(want)) {
    EXPECT_EQ(j, want > 0 ? "Infinity" : "-Infinity") << path;
  } else {
    ASSERT_TRUE(j.is_number()) << path << ": " << j.dump();
    EXPECT_EQ(j.get<double>(), want) << path;
  }
}

void compare_message(const pb::Message& m, const json& j, const std::string& path);

// One value of field f (element i of a repeated field, or the singular value when i < 0).
void compare_value(const pb::Message& m, const pb::FieldDescriptor* f, int i, const json& j,
                   const std::string& path) {
  const pb::Reflection* r = m.GetReflection();
  const bool rep = i >= 0;
  switch (f->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      expect_number(j, rep ? r->GetRepeatedDouble(m, f, i) : r->GetDouble(m, f), path);
      break;
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      // protobufjs widens the float to a double: exact.
      expect_number(j, static_cast<double>(rep ? r->GetRepeatedFloat(m, f, i) : r->GetFloat(m, f)),
                    path);
      break;
    case pb::FieldDescriptor::CPPTYPE_INT32:
      EXPECT_EQ(j, rep ? r->GetRepeatedInt32(m, f, i) : r->GetInt32(m, f)) << path;
      break;
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      EXPECT_EQ(j, rep ? r->GetRepeatedUInt32(m, f, i) : r->GetUInt32(m, f)) << path;
      break;
    case pb::FieldDescriptor::CPPTYPE_INT64:  // longs as strings
      EXPECT_EQ(j, std::to_string(rep ? r->GetRepeatedInt64(m, f, i) : r->GetInt64(m, f))) << path;
      break;
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      EXPECT_EQ(j, std::to_string(rep ? r->GetRepeatedUInt64(m, f, i) : r->GetUInt64(m, f)))
          << path;
      break;
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      EXPECT_EQ(j, rep ? r->GetRepeatedBool(m, f, i) : r->GetBool(m, f)) << path;
      break;
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      EXPECT_EQ(j, (rep ? r->GetRepeatedEnum(m, f, i) : r->GetEnum(m, f))->name()) << path;
      break;
    case pb::FieldDescriptor::CPPTYPE_STRING: {
      const std::string v = rep ? r->GetRepeatedString(m, f, i) : r->GetString(m, f);
      ASSERT_TRUE(j.is_string()) << path;
      if (f->type() == pb::FieldDescriptor::TYPE_BYTES) {
        EXPECT_EQ(base64_decode(j.get<std::string>()), v) << path;
      } else {
        EXPECT_EQ(j.get<std::string>(), v) << path;
      }
      break;
    }
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      compare_message(rep ? r->GetRepeatedMessage(m, f, i) : r->GetMessage(m, f), j, path);
      break;
  }
}

void compare_message(const pb::Message& m, const json& j, const std::string& path) {
  ASSERT_TRUE(j.is_object()) << path << ": " << j.dump();
  const pb::Descriptor* d = m.GetDescriptor();
  const pb::Reflection* r = m.GetReflection();
  for (int k = 0; k < d->field_count(); ++k) {
    const pb::FieldDescriptor* f = d->field(k);
    const std::string p = path + "." + f->name();
    if (f->is_map()) {
      ASSERT_TRUE(j.contains(f->name()) && j[f->name()].is_object()) << p;
      const json& jm = j[f->name()];
      EXPECT_EQ(jm.size(), static_cast<std::size_t>(r->FieldSize(m, f))) << p;
      const pb::Descriptor* entry = f->message_type();
      for (int i = 0; i < r->FieldSize(m, f); ++i) {
        const pb::Message& e = r->GetRepeatedMessage(m, f, i);
        const std::string key = e.GetReflection()->GetString(e, entry->map_key());
        ASSERT_TRUE(jm.contains(key)) << p << "[" << key << "]";
        compare_value(e, entry->map_value(), -1, jm[key], p + "[" + key + "]");
      }
    } else if (f->is_repeated()) {
      ASSERT_TRUE(j.contains(f->name()) && j[f->name()].is_array()) << p;
      const json& ja = j[f->name()];
      ASSERT_EQ(ja.size(), static_cast<std::size_t>(r->FieldSize(m, f))) << p;
      for (int i = 0; i < r->FieldSize(m, f); ++i)
        compare_value(m, f, i, ja[static_cast<std::size_t>(i)], p + "[" + std::to_string(i) + "]");
    } else if (f->has_presence() && !r->HasField(m, f)) {
      EXPECT_TRUE(!j.contains(f->name()) || j[f->name()].is_null()) << p << ": " << j[f->name()];
    } else {
      ASSERT_TRUE(j.contains(f->name())) << p << " missing in " << j.dump();
      compare_value(m, f, -1, j[f->name()], p);
    }
  }
}

std::vector<v1> sample_messages() {
  std::vector<v1> out;
  v1 a;  // extremes
  a.set_f_double(std::numeric_limits<double>::max());
  a.set_f_float(std::numeric_limits<float>::max());
  a.set_f_int32(std::numeric_limits<std::int32_t>::min());
  a.set_f_int64(std::numeric_limits<std::int64_t>::min());
  a.set_f_uint32(std::numeric_limits<std::uint32_t>::max());
  a.set_f_uint64(std::numeric_limits<std::uint64_t>::max());
  a.set_f_sint32(-123456789);
  a.set_f_sint64(std::numeric_limits<std::int64_t>::max());
  a.set_f_fixed32(4000000000U);
  a.set_f_fixed64(18000000000000000000ULL);
  a.set_f_sfixed32(-2000000000);
  a.set_f_sfixed64(-9000000000000000000LL);
  a.set_f_bool(true);
  a.set_f_string("Ålesund \"kai\" ⚓\n\ttab");
  a.set_f_bytes(std::string("\x00\xff\x10\x80zz", 6));
  a.set_f_enum(::alongside::interop::v1::MODE_SAFE);
  a.mutable_f_inner()->set_x_m(-0.125);
  a.mutable_f_inner()->set_label("inner");
  a.mutable_f_inner()->add_steps(-1);
  a.mutable_f_inner()->add_steps(2147483647);
  a.mutable_f_inner()->set_mode(::alongside::interop::v1::MODE_COORDINATING);
  for (double v : {1e-300, -2.5, std::nan(""), -std::numeric_limits<double>::infinity(), 0.1 + 0.2})
    a.add_r_double(v);
  a.add_r_int64(9007199254740993LL);  // 2^53 + 1: not a JS number
  a.add_r_int64(-1);
  a.add_r_string("");
  a.add_r_string("two");
  for (int i = 0; i < 3; ++i) {
    auto* in = a.add_r_inner();
    in->set_x_m(i * 1.5);
    in->set_label("r" + std::to_string(i));
    in->set_mode(static_cast<::alongside::interop::v1::Mode>(i));
  }
  a.add_r_enum(::alongside::interop::v1::MODE_SAFE);
  a.add_r_enum(::alongside::interop::v1::MODE_UNSPECIFIED);
  a.set_o_int32(0);  // present although zero
  (*a.mutable_m_counts())["lost"] = 4294967296LL;
  (*a.mutable_m_counts())["gaps"] = -3;
  a.mutable_stamp()->set_seconds(1797500000);
  a.mutable_stamp()->set_nanos(999999999);
  out.push_back(a);
  out.emplace_back();  // every field at its default, nothing present
  for (int k = 0; k < 40; ++k) {
    v1 c;
    c.set_f_double(59.4 + k * 1e-7);
    c.set_f_float(static_cast<float>(k) / 3.0F);
    c.set_f_int64(1797500000000000000LL + k);
    c.set_f_uint32(static_cast<std::uint32_t>(k));
    c.set_f_string("sample " + std::to_string(k));
    c.set_f_enum(static_cast<::alongside::interop::v1::Mode>(k % 3));
    c.mutable_f_inner()->set_x_m(k);
    if (k % 2 == 0) c.set_o_int32(-k);
    for (int i = 0; i < k % 5; ++i) c.add_r_double(i * 0.5);
    if (k == 7) c.set_f_float(-std::numeric_limits<float>::infinity());
    out.push_back(c);
  }
  return out;
}

class McapInterop : public ::testing::TestWithParam<Compression> {};

TEST_P(McapInterop, NodeMcapCoreAndProtobufjsReadEveryFieldAsWritten) {
  const std::string log = temp_path(GetParam() == Compression::kZstd ? "zstd.mcap" : "none.mcap");
  const auto messages = sample_messages();
  {
    WriterOptions o;
    o.compression = GetParam();
    o.chunk_bytes = 1024;  // several chunks
    Writer w(log, o);
    const auto s =
        w.add_schema(v1::descriptor()->full_name(), "protobuf", descriptor_set(v1::descriptor()));
    const auto ch = w.add_channel(s, "/interop/all_kinds", "protobuf",
                                  {{"schema_version", "1"}, {"note", "interop"}});
    const auto raw = w.add_channel(0, "/interop/raw", "application/octet-stream", {});
    w.add_metadata("alongside.fleet", {{"time_scale", "1"}});
    for (std::size_t i = 0; i < messages.size(); ++i) {
      const auto t = 1797500000000000000ULL + i * 100'000'000ULL;
      w.write(ch, static_cast<std::uint32_t>(i), t, t - 7, messages[i].SerializeAsString());
      w.write(raw, static_cast<std::uint32_t>(i), t, t, std::string("\x01\x02", 2));
    }
    w.close();
  }
  const NodeRun run = run_checker(log);
  ASSERT_FALSE(run.out.is_discarded()) << run.raw;
  EXPECT_EQ(run.exit_code, 0) << run.out["errors"].dump(2);
  const json& o = run.out;
  EXPECT_EQ(o["reader"], "indexed");
  EXPECT_EQ(o["complete"], true);
  EXPECT_EQ(o["errors"].size(), 0U) << o["errors"].dump(2);
  EXPECT_EQ(o["checks"]["summary_crc"], "ok");
  EXPECT_EQ(o["checks"]["data_section_crc"], "ok");
  EXPECT_EQ(o["checks"]["chunk_crcs"], "ok");
  EXPECT_EQ(o["checks"]["statistics"], "ok");
  EXPECT_EQ(o["header"]["library"], "alongside");
  EXPECT_EQ(o["statistics"]["message_count"], std::to_string(2 * messages.size()));
  ASSERT_EQ(o["channels"].size(), 2U);
  const json& c0 = o["channels"][0];
  EXPECT_EQ(c0["topic"], "/interop/all_kinds");
  EXPECT_EQ(c0["schema"], "alongside.interop.v1.AllKinds");
  EXPECT_EQ(c0["schema_encoding"], "protobuf");
  EXPECT_EQ(c0["encoding"], "protobuf");
  EXPECT_EQ(c0["metadata"], (json{{"schema_version", "1"}, {"note", "interop"}}));
  EXPECT_EQ(c0["count"], messages.size());
  EXPECT_EQ(o["channels"][1]["schema"], nullptr);
  ASSERT_EQ(o["metadata"].size(), 1U);
  EXPECT_EQ(o["metadata"][0]["name"], "alongside.fleet");
  // Every message, every field.
  std::size_t seen = 0;
  for (const json& m : o["messages"]) {
    const auto seq = m["sequence"].get<std::size_t>();
    ASSERT_LT(seq, messages.size());
    const auto t = 1797500000000000000ULL + seq * 100'000'000ULL;
    if (m["channel"] == 2) {
      EXPECT_EQ(base64_decode(m["data"].get<std::string>()), std::string("\x01\x02", 2));
      continue;
    }
    ++seen;
    EXPECT_EQ(m["topic"], "/interop/all_kinds");
    EXPECT_EQ(m["log_time"], std::to_string(t));
    EXPECT_EQ(m["publish_time"], std::to_string(t - 7));
    ASSERT_TRUE(m.contains("message")) << m.dump();
    compare_message(messages[seq], m["message"], "AllKinds#" + std::to_string(seq));
  }
  EXPECT_EQ(seen, messages.size());
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapInterop,
                         ::testing::Values(Compression::kNone, Compression::kZstd),
                         [](const auto& param_info) {
                           return param_info.param == Compression::kZstd ? "Zstd" : "None";
                         });

// A torn log (cut inside its last chunk): the checker falls back to the stream reader, says
// the file is incomplete (exit 1) and still decodes the messages of the complete chunks, the
// same ones alongside::mcap::Reader recovers.
TEST(McapInteropTorn, StreamReaderReadsTheCompleteChunks) {
  const std::string log = temp_path("torn.mcap");
  const auto messages = sample_messages();
  {
    WriterOptions o;
    o.chunk_bytes = 1024;
    Writer w(log, o);
    const auto s =
        w.add_schema(v1::descriptor()->full_name(), "protobuf", descriptor_set(v1::descriptor()));
    const auto ch = w.add_channel(s, "/interop/all_kinds", "protobuf", {});
    for (std::size_t i = 0; i < messages.size(); ++i)
      w.write(ch, static_cast<std::uint32_t>(i), i, i, messages[i].SerializeAsString());
    w.flush();
    // SIGKILL stand-in: a last chunk half written and no summary.
    const auto size = w.bytes_written();
    w.write(ch, 999, 999, 999, messages[0].SerializeAsString());
    w.flush();
    const auto torn = size + (w.bytes_written() - size) / 2;
    w.close();
    fs::resize_file(log, torn);
  }
  std::uint64_t ours = 0;
  {
    Reader r(log);
    Handlers h;
    h.on_message = [&](const MessageView&) { ++ours; };
    r.read(h);
  }
  EXPECT_EQ(ours, messages.size());
  const NodeRun run = run_checker(log);
  ASSERT_FALSE(run.out.is_discarded()) << run.raw;
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.out["reader"], "stream");
  EXPECT_EQ(run.out["complete"], false);
  EXPECT_FALSE(run.out["errors"].empty());
  ASSERT_EQ(run.out["messages"].size(), ours);
  for (const json& m : run.out["messages"]) {
    const auto seq = m["sequence"].get<std::size_t>();
    ASSERT_LT(seq, messages.size());
    compare_message(messages[seq], m["message"], "AllKinds#" + std::to_string(seq));
  }
}

// The reverse: what @mcap/core's McapWriter writes (schemas and channels repeated inside
// chunks, or messages as standalone records, an attachment, channel ids from 0),
// alongside::mcap::Reader reads whole, with no problem.
class McapInteropReverse : public ::testing::TestWithParam<bool> {};

TEST_P(McapInteropReverse, OurReaderReadsMcapCoreFilesWhole) {
  const bool chunked = GetParam();
  const std::string log = temp_path(chunked ? "mcap_core_chunked.mcap" : "mcap_core_flat.mcap");
  const std::string cmd = std::string("'") + ALONGSIDE_NODE + "' '" + ALONGSIDE_WRITE_MCAP + "' '" +
                          log + "'" + (chunked ? "" : " --no-chunks");
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  Reader r(log);
  EXPECT_EQ(r.library(), "mcap-core-interop");
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<std::string> metadata;
  std::size_t n = 0;
  Handlers h;
  h.on_schema = [&](const Schema& s) { schemas.push_back(s); };
  h.on_channel = [&](const Channel& c) { channels.push_back(c); };
  h.on_metadata = [&](std::string_view name, const std::map<std::string, std::string>& kv) {
    metadata.push_back(std::string(name) + ":" + kv.at("k"));
  };
  h.on_message = [&](const MessageView& m) {
    EXPECT_EQ(m.sequence, n);
    const std::uint64_t t = 1000000000ULL + n * 1000000ULL;
    EXPECT_EQ(m.log_time_ns, t);
    EXPECT_EQ(m.publish_time_ns, t - 1);
    EXPECT_EQ(m.data, "{\"i\":" + std::to_string(n) + "}");
    // Its channel was handed over before it (McapWriter declares a channel at its first
    // message).
    const auto c = std::find_if(channels.begin(), channels.end(),
                                [&](const Channel& x) { return x.id == m.channel_id; });
    EXPECT_TRUE(c != channels.end() && c->topic == (n % 2 == 0 ? "/interop/json" : "/interop/raw"))
        << "message " << n << " channel " << m.channel_id;
    ++n;
  };
  const ReadResult res = r.read(h);
  std::string problems;
  for (const auto& p : res.problems)
    problems += "@" + std::to_string(p.offset) + " " + p.reason + "\n";
  EXPECT_TRUE(res.complete) << problems;
  EXPECT_TRUE(res.problems.empty()) << problems;
  EXPECT_EQ(n, 500U);
  ASSERT_EQ(schemas.size(), 1U);
  EXPECT_EQ(schemas[0].name, "interop.Json");
  EXPECT_EQ(schemas[0].encoding, "jsonschema");
  EXPECT_EQ(schemas[0].data, "{\"type\":\"object\"}");
  ASSERT_EQ(channels.size(), 2U);
  EXPECT_EQ(channels[0].topic, "/interop/json");
  EXPECT_EQ(channels[0].schema_id, schemas[0].id);
  EXPECT_EQ(channels[0].metadata.at("note"), "mcap-core");
  EXPECT_EQ(channels[1].schema_id, 0);
  EXPECT_EQ(metadata, std::vector<std::string>{"interop:v"});
  ASSERT_TRUE(res.statistics.has_value());
  EXPECT_EQ(res.statistics->message_count, 500U);
  EXPECT_EQ(res.chunks > 1, chunked);
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapInteropReverse, ::testing::Values(true, false),
                         [](const auto& param_info) {
                           return param_info.param ? "Chunked" : "Flat";
                         });

}  // namespace
}  // namespace alongside::mcap
