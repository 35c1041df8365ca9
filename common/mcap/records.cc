// MCAP record serialization shared by the writer and the reader (https://mcap.dev/spec
// "Serialization" and the Schema / Channel / Statistics record layouts).
#include "common/mcap/records.h"

#include <zlib.h>

#include <cstdio>

namespace alongside::mcap {

std::string opcode_name(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader:
      return "Header";
    case Opcode::kFooter:
      return "Footer";
    case Opcode::kSchema:
      return "Schema";
    case Opcode::kChannel:
      return "Channel";
    case Opcode::kMessage:
      return "Message";
    case Opcode::kChunk:
      return "Chunk";
    case Opcode::kMessageIndex:
      return "Message Index";
    case Opcode::kChunkIndex:
      return "Chunk Index";
    case Opcode::kAttachment:
      return "Attachment";
    case Opcode::kAttachmentIndex:
      return "Attachment Index";
    case Opcode::kStatistics:
      return "Statistics";
    case Opcode::kMetadata:
      return "Metadata";
    case Opcode::kMetadataIndex:
      return "Metadata Index";
    case Opcode::kSummaryOffset:
      return "Summary Offset";
    case Opcode::kDataEnd:
      return "Data End";
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "opcode 0x%02x", static_cast<unsigned>(opcode));
  return buf;
}

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc) {
  // zlib's crc32 takes uInt lengths: feed large ranges in pieces.
  uLong c = crc;
  const auto* p = reinterpret_cast<const Bytef*>(bytes.data());
  std::size_t n = bytes.size();
  while (n > 0) {
    const auto piece = static_cast<uInt>(n > (1U << 30) ? (1U << 30) : n);
    c = ::crc32(c, p, piece);
    p += piece;
    n -= piece;
  }
  return static_cast<std::uint32_t>(c);
}

namespace detail {

void Encoder::string_map(const std::map<std::string, std::string>& m) {
  std::uint64_t bytes = 0;
  for (const auto& [k, v] : m) bytes += 8 + k.size() + v.size();
  u32(static_cast<std::uint32_t>(bytes));
  for (const auto& [k, v] : m) {
    str(k);
    str(v);
  }
}

void Decoder::fail(std::uint64_t n) {
  if (ok_) {
    error_ = "needs " + std::to_string(n) + " bytes at content offset " + std::to_string(pos_) +
             ", record has " + std::to_string(in_.size());
  }
  ok_ = false;
}

std::map<std::string, std::string> Decoder::string_map() {
  std::map<std::string, std::string> m;
  Decoder body(raw(u32()));
  if (!ok_) return m;
  while (body.ok() && body.remaining() > 0) {
    std::string k(body.str());
    std::string v(body.str());
    if (body.ok()) m.emplace(std::move(k), std::move(v));
  }
  if (!body.ok()) {
    ok_ = false;
    error_ = "map entry " + body.error();
  }
  return m;
}

std::uint64_t read_le64(const char* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

void encode_schema(Encoder& e, const Schema& s) {
  const auto at = e.begin_record(Opcode::kSchema);
  e.u16(s.id);
  e.str(s.name);
  e.str(s.encoding);
  e.str(s.data);  // Bytes: uint32 length prefix, as String
  e.end_record(at);
}

void encode_channel(Encoder& e, const Channel& c) {
  const auto at = e.begin_record(Opcode::kChannel);
  e.u16(c.id);
  e.u16(c.schema_id);
  e.str(c.topic);
  e.str(c.message_encoding);
  e.string_map(c.metadata);
  e.end_record(at);
}

void encode_statistics(Encoder& e, const Statistics& s) {
  const auto at = e.begin_record(Opcode::kStatistics);
  e.u64(s.message_count);
  e.u16(s.schema_count);
  e.u32(s.channel_count);
  e.u32(s.attachment_count);
  e.u32(s.metadata_count);
  e.u32(s.chunk_count);
  e.u64(s.message_start_time);
  e.u64(s.message_end_time);
  e.u32(static_cast<std::uint32_t>(s.channel_message_counts.size() * 10));
  for (const auto& [id, n] : s.channel_message_counts) {
    e.u16(id);
    e.u64(n);
  }
  e.end_record(at);
}

std::optional<Schema> decode_schema(Decoder& d) {
  Schema s;
  s.id = d.u16();
  s.name = d.str();
  s.encoding = d.str();
  s.data = d.str();
  if (!d.ok()) return std::nullopt;
  return s;
}

std::optional<Channel> decode_channel(Decoder& d) {
  Channel c;
  c.id = d.u16();
  c.schema_id = d.u16();
  c.topic = d.str();
  c.message_encoding = d.str();
  c.metadata = d.string_map();
  if (!d.ok()) return std::nullopt;
  return c;
}

std::optional<Statistics> decode_statistics(Decoder& d) {
  Statistics s;
  s.message_count = d.u64();
  s.schema_count = d.u16();
  s.channel_count = d.u32();
  s.attachment_count = d.u32();
  s.metadata_count = d.u32();
  s.chunk_count = d.u32();
  s.message_start_time = d.u64();
  s.message_end_time = d.u64();
  Decoder counts(d.raw(d.u32()));
  while (d.ok() && counts.ok() && counts.remaining() > 0) {
    const auto id = counts.u16();
    const auto n = counts.u64();
    if (counts.ok()) s.channel_message_counts[id] = n;
  }
  if (!d.ok() || !counts.ok()) return std::nullopt;
  return s;
}

}  // namespace detail
}  // namespace alongside::mcap
