// MCAP linear Reader and recover() (https://mcap.dev/spec: "Records", "Chunk" (compression ""
// or "zstd", uncompressed_crc), "Data End" (data_section_crc over the file from its first
// byte up to Data End), "Footer" (summary_crc from summary_start through the Footer's
// summary_offset_start field), unknown opcodes skipped).
//
// The scan reads one record at a time with pread(), length-checked against the file size
// taken at open, so a torn tail is found by arithmetic, never by reading past the end.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <set>
#include <utility>

#include "common/mcap/mcap.h"
#include "common/mcap/records.h"

namespace alongside::mcap {

FormatError::FormatError(std::string path, std::uint64_t offset, std::string reason)
    : std::runtime_error("mcap: file=" + path + " offset=" + std::to_string(offset) + ": " +
                         reason),
      path_(std::move(path)),
      offset_(offset),
      reason_(std::move(reason)) {}

namespace {

std::string hex_bytes(std::string_view b) {
  std::string s;
  char buf[4];
  for (std::size_t i = 0; i < b.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%02x", static_cast<unsigned char>(b[i]));
    if (i > 0) s += ' ';
    s += buf;
  }
  return s;
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

/// Sanity bound on a chunk's declared uncompressed size (a corrupt field must not make the
/// reader allocate terabytes): 4 GiB.
constexpr std::uint64_t kMaxChunkUncompressed = std::uint64_t{1} << 32;

// The open file; Reader::Impl is one (named here so that the scan below can take it).
struct ReaderFile {
  std::string path;
  int fd = -1;
  std::uint64_t size = 0;
  std::uint64_t header_end = 0;
  std::string profile, library;

  ReaderFile() = default;
  ReaderFile(const ReaderFile&) = delete;
  ReaderFile& operator=(const ReaderFile&) = delete;
  ~ReaderFile() {
    if (fd >= 0) ::close(fd);
  }

  // Reads exactly n bytes at off (the caller checked off + n <= size). False on I/O error.
  bool pread_all(std::uint64_t off, std::uint64_t n, std::string& out) const {
    out.resize(n);
    std::uint64_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd, out.data() + done, n - done, static_cast<off_t>(off + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        out.resize(done);
        return false;
      }
      done += static_cast<std::uint64_t>(r);
    }
    return true;
  }
};

}  // namespace

struct Reader::Impl : ReaderFile {};

Reader::Reader(std::string path) : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.path = std::move(path);
  r.fd = ::open(r.path.c_str(), O_RDONLY | O_CLOEXEC);
  if (r.fd < 0) {
    throw FormatError(r.path, 0, std::string("cannot open: ") + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(r.fd, &st) != 0) {
    throw FormatError(r.path, 0, std::string("cannot stat: ") + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) throw FormatError(r.path, 0, "not a regular file");
  r.size = static_cast<std::uint64_t>(st.st_size);
  if (r.size == 0) throw FormatError(r.path, 0, "empty file (0 bytes), not an MCAP file");
  std::string buf;
  const std::uint64_t head = std::min<std::uint64_t>(r.size, kMagic.size());
  if (!r.pread_all(0, head, buf)) {
    throw FormatError(r.path, 0, std::string("read failed: ") + std::strerror(errno));
  }
  if (buf != kMagic.substr(0, head)) {
    std::string reason =
        "not an MCAP file (magic " + hex_bytes(buf) + ", expected " + hex_bytes(kMagic) + ")";
    if (buf.size() >= 5 && buf.substr(0, 5) == kMagic.substr(0, 5)) {
      reason = "unsupported MCAP major version '" + std::string(1, buf[5]) + "' (magic " +
               hex_bytes(buf) + ", this reader reads '0')";
    }
    throw FormatError(r.path, 0, reason);
  }
  if (r.size < kMagic.size()) {
    throw FormatError(r.path, r.size,
                      "truncated magic: file of " + std::to_string(r.size) + " bytes");
  }
  const std::uint64_t at = kMagic.size();
  if (r.size - at < detail::kRecordPrefix) {
    throw FormatError(
        r.path, at,
        "torn Header: record header of 9 bytes, file ends at " + std::to_string(r.size));
  }
  if (!r.pread_all(at, detail::kRecordPrefix, buf)) {
    throw FormatError(r.path, at, std::string("read failed: ") + std::strerror(errno));
  }
  const auto op = static_cast<std::uint8_t>(buf[0]);
  const std::uint64_t len = detail::read_le64(buf.data() + 1);
  if (op != static_cast<std::uint8_t>(Opcode::kHeader)) {
    throw FormatError(r.path, at, "first record is " + opcode_name(op) + ", expected Header");
  }
  if (len > r.size - at - detail::kRecordPrefix) {
    throw FormatError(r.path, at,
                      "torn Header: Header of " + std::to_string(len + detail::kRecordPrefix) +
                          " bytes, file ends at " + std::to_string(r.size));
  }
  if (!r.pread_all(at + detail::kRecordPrefix, len, buf)) {
    throw FormatError(r.path, at, std::string("read failed: ") + std::strerror(errno));
  }
  detail::Decoder d(buf);
  r.profile = d.str();
  r.library = d.str();
  if (!d.ok()) throw FormatError(r.path, at, "bad Header: " + d.error());
  r.header_end = at + detail::kRecordPrefix + len;
}

Reader::~Reader() = default;
Reader::Reader(Reader&&) noexcept = default;
Reader& Reader::operator=(Reader&&) noexcept = default;

const std::string& Reader::path() const { return impl_->path; }
std::uint64_t Reader::file_size() const { return impl_->size; }
const std::string& Reader::profile() const { return impl_->profile; }
const std::string& Reader::library() const { return impl_->library; }

namespace {

/// One scan of a file.
class Scan {
 public:
  Scan(const ReaderFile& file, const Handlers& h) : f_(file), h_(h) {}

  ReadResult run();

 private:
  void problem(std::uint64_t offset, std::string reason) {
    result_.problems.push_back({offset, std::move(reason)});
  }
  void on_schema(const Schema& s, std::uint64_t offset);
  void on_channel(const Channel& c, std::uint64_t offset);
  void on_message(const MessageView& m);
  void chunk(std::uint64_t offset, std::string_view content);
  bool message(std::string_view content, std::uint64_t offset, MessageView& m) const;

  const ReaderFile& f_;
  const Handlers& h_;
  ReadResult result_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::set<std::uint16_t> noted_unknown_channels_;
  std::set<std::uint16_t> noted_redefined_schemas_, noted_redefined_channels_;
  std::set<std::uint64_t> chunk_offsets_;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> unknown_;  // first, count
  std::string decompressed_;
};

void Scan::on_schema(const Schema& s, std::uint64_t offset) {
  auto it = schemas_.find(s.id);
  if (it == schemas_.end()) {
    schemas_.emplace(s.id, s);
    if (h_.on_schema) h_.on_schema(s);
  } else if (!(it->second == s) && noted_redefined_schemas_.insert(s.id).second) {
    problem(offset, "Schema at offset " + std::to_string(offset) + ": id " + std::to_string(s.id) +
                        " (" + s.name +
                        ") redefined with other "
                        "content; kept the first (" +
                        it->second.name + ")");
  }
}

void Scan::on_channel(const Channel& c, std::uint64_t offset) {
  auto it = channels_.find(c.id);
  if (it == channels_.end()) {
    channels_.emplace(c.id, c);
    if (h_.on_channel) h_.on_channel(c);
  } else if (!(it->second == c) && noted_redefined_channels_.insert(c.id).second) {
    problem(offset, "Channel at offset " + std::to_string(offset) + ": id " + std::to_string(c.id) +
                        " (" + c.topic +
                        ") redefined with other "
                        "content; kept the first (" +
                        it->second.topic + ")");
  }
}

void Scan::on_message(const MessageView& m) {
  if (channels_.count(m.channel_id) == 0 && noted_unknown_channels_.insert(m.channel_id).second) {
    problem(m.offset, "Message at offset " + std::to_string(m.offset) + ": channel id " +
                          std::to_string(m.channel_id) + " has no Channel record before it");
  }
  result_.messages += 1;
  if (h_.on_message) h_.on_message(m);
}

bool Scan::message(std::string_view content, std::uint64_t offset, MessageView& m) const {
  detail::Decoder d(content);
  m.channel_id = d.u16();
  m.sequence = d.u32();
  m.log_time_ns = d.u64();
  m.publish_time_ns = d.u64();
  if (!d.ok()) return false;
  m.data = content.substr(d.pos());
  m.offset = offset;
  return true;
}

void Scan::chunk(std::uint64_t offset, std::string_view content) {
  const std::string at = "Chunk at offset " + std::to_string(offset) + ": ";
  chunk_offsets_.insert(offset);
  detail::Decoder d(content);
  d.u64();  // message_start_time
  d.u64();  // message_end_time
  const std::uint64_t uncompressed_size = d.u64();
  const std::uint32_t uncompressed_crc = d.u32();
  const std::string_view compression = d.str();
  const std::string_view payload = d.raw(d.u64());
  if (!d.ok()) {
    problem(offset, at + "bad record (" + d.error() + "), chunk skipped");
    return;
  }
  std::string_view records;
  if (compression.empty()) {
    records = payload;
    if (payload.size() != uncompressed_size) {
      problem(offset, at + "uncompressed records of " + std::to_string(payload.size()) +
                          " bytes, uncompressed_size says " + std::to_string(uncompressed_size) +
                          ", chunk skipped");
      return;
    }
  } else if (compression == "zstd") {
    if (uncompressed_size > kMaxChunkUncompressed) {
      problem(offset, at + "uncompressed_size " + std::to_string(uncompressed_size) +
                          " beyond the reader's 4 GiB limit, chunk skipped");
      return;
    }
    // The frame's own content size, when the compressor recorded it (ours does), must agree
    // before anything is allocated: a corrupt size field must not cost a huge allocation.
    const unsigned long long frame_size = ZSTD_getFrameContentSize(payload.data(), payload.size());
    if (frame_size == ZSTD_CONTENTSIZE_ERROR) {
      problem(offset, at + "not a zstd frame, chunk skipped");
      return;
    }
    if (frame_size != ZSTD_CONTENTSIZE_UNKNOWN && frame_size != uncompressed_size) {
      problem(offset, at + "zstd frame of " + std::to_string(frame_size) +
                          " bytes, uncompressed_size says " + std::to_string(uncompressed_size) +
                          ", chunk skipped");
      return;
    }
    decompressed_.resize(uncompressed_size);
    const std::size_t n =
        ZSTD_decompress(decompressed_.data(), decompressed_.size(), payload.data(), payload.size());
    if (ZSTD_isError(n)) {
      problem(offset,
              at + "zstd decompression failed (" + ZSTD_getErrorName(n) + "), chunk skipped");
      return;
    }
    if (n != uncompressed_size) {
      problem(offset, at + "zstd gave " + std::to_string(n) + " bytes, uncompressed_size says " +
                          std::to_string(uncompressed_size) + ", chunk skipped");
      return;
    }
    records = decompressed_;
  } else {
    problem(offset,
            at + "unsupported compression '" + std::string(compression) + "', chunk skipped");
    return;
  }
  if (uncompressed_crc != 0) {
    const std::uint32_t crc = crc32(records);
    if (crc != uncompressed_crc) {
      problem(offset, at + "CRC mismatch (stored " + hex32(uncompressed_crc) + ", computed " +
                          hex32(crc) + "), chunk skipped");
      return;
    }
  }
  // Validate every record first: a chunk is handed over whole or not at all.
  struct Item {
    std::uint8_t op;
    std::string_view content;
  };
  std::vector<Item> items;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::size_t pos = 0;
  while (pos < records.size()) {
    if (records.size() - pos < detail::kRecordPrefix) {
      problem(offset, at + "record at chunk offset " + std::to_string(pos) +
                          ": record header of 9 bytes overruns the chunk's " +
                          std::to_string(records.size()) + " bytes, chunk skipped");
      return;
    }
    const auto op = static_cast<std::uint8_t>(records[pos]);
    const std::uint64_t len = detail::read_le64(records.data() + pos + 1);
    if (len > records.size() - pos - detail::kRecordPrefix) {
      problem(offset, at + "record at chunk offset " + std::to_string(pos) + ": " +
                          opcode_name(op) + " of " + std::to_string(len + 9) +
                          " bytes overruns the chunk's " + std::to_string(records.size()) +
                          " bytes, chunk skipped");
      return;
    }
    const std::string_view body = records.substr(pos + detail::kRecordPrefix, len);
    if (op == static_cast<std::uint8_t>(Opcode::kMessage)) {
      MessageView m;
      if (!message(body, offset, m)) {
        problem(offset, at + "Message at chunk offset " + std::to_string(pos) +
                            ": shorter than its 22 fixed bytes, chunk skipped");
        return;
      }
    } else if (op == static_cast<std::uint8_t>(Opcode::kSchema) ||
               op == static_cast<std::uint8_t>(Opcode::kChannel)) {
      detail::Decoder rd(body);
      const bool ok = op == static_cast<std::uint8_t>(Opcode::kSchema)
                          ? detail::decode_schema(rd).has_value()
                          : detail::decode_channel(rd).has_value();
      if (!ok) {
        problem(offset, at + opcode_name(op) + " at chunk offset " + std::to_string(pos) +
                            ": bad record (" + rd.error() + "), chunk skipped");
        return;
      }
    } else {
      problem(offset, at + opcode_name(op) + " at chunk offset " + std::to_string(pos) +
                          " not allowed in a chunk, skipped");
      pos += detail::kRecordPrefix + len;
      continue;
    }
    items.push_back({op, body});
    pos += detail::kRecordPrefix + len;
  }
  for (const Item& it : items) {
    detail::Decoder rd(it.content);
    if (it.op == static_cast<std::uint8_t>(Opcode::kMessage)) {
      MessageView m;
      message(it.content, offset, m);
      on_message(m);
    } else if (it.op == static_cast<std::uint8_t>(Opcode::kSchema)) {
      on_schema(*detail::decode_schema(rd), offset);
    } else {
      on_channel(*detail::decode_channel(rd), offset);
    }
  }
  result_.chunks += 1;
}

ReadResult Scan::run() {
  result_.profile = f_.profile;
  result_.library = f_.library;
  const std::uint64_t size = f_.size;
  std::string buf;
  // The data section CRC starts at the first byte of the file: magic and Header.
  std::uint32_t data_crc = 0;
  if (!f_.pread_all(0, f_.header_end, buf)) {
    problem(0, "read failed at offset 0: " + std::string(std::strerror(errno)));
    return result_;
  }
  data_crc = crc32(buf, data_crc);
  std::uint64_t pos = f_.header_end;
  result_.good_bytes = pos;
  bool in_summary = false, data_crc_ok = true, summary_crc_ok = true, footer_ok = false;
  std::uint64_t summary_start = 0;
  std::uint32_t summary_crc = 0;
  std::uint64_t chunk_indexes = 0;
  char prefix[detail::kRecordPrefix];
  while (true) {
    if (pos == size) {
      problem(pos, std::string(in_summary ? "summary section" : "data section") +
                       " ends at offset " + std::to_string(pos) +
                       " (end of file) without a Footer: the writer did not close the file");
      break;
    }
    if (size - pos < detail::kRecordPrefix) {
      std::string what = "record header";
      if (size - pos >= 1) {
        std::string b;
        f_.pread_all(pos, 1, b);
        if (!b.empty()) what = opcode_name(static_cast<std::uint8_t>(b[0])) + " record header";
      }
      problem(pos, "torn tail at offset " + std::to_string(pos) + ": " + what +
                       " of 9 bytes, file ends at " + std::to_string(size));
      break;
    }
    if (!f_.pread_all(pos, detail::kRecordPrefix, buf)) {
      problem(pos, "read failed at offset " + std::to_string(pos) + ": " + std::strerror(errno));
      break;
    }
    std::memcpy(prefix, buf.data(), sizeof prefix);
    const auto op = static_cast<std::uint8_t>(prefix[0]);
    const std::uint64_t len = detail::read_le64(prefix + 1);
    if (len > size - pos - detail::kRecordPrefix) {
      const std::uint64_t total = len > UINT64_MAX - 9 ? len : len + detail::kRecordPrefix;
      problem(pos, "torn tail at offset " + std::to_string(pos) + ": " + opcode_name(op) + " of " +
                       std::to_string(total) + " bytes, file ends at " + std::to_string(size));
      break;
    }
    std::string content;
    if (!f_.pread_all(pos + detail::kRecordPrefix, len, content)) {
      problem(pos, "read failed at offset " + std::to_string(pos) + ": " + std::strerror(errno));
      break;
    }
    const std::string_view prefix_view(prefix, sizeof prefix);
    const std::uint64_t next = pos + detail::kRecordPrefix + len;
    const std::string at = opcode_name(op) + " at offset " + std::to_string(pos) + ": ";
    detail::Decoder d(content);
    bool stop = false;
    if (!in_summary && op != static_cast<std::uint8_t>(Opcode::kDataEnd) &&
        op != static_cast<std::uint8_t>(Opcode::kFooter)) {
      data_crc = crc32(content, crc32(prefix_view, data_crc));
    }
    if (in_summary && op != static_cast<std::uint8_t>(Opcode::kFooter)) {
      summary_crc = crc32(content, crc32(prefix_view, summary_crc));
    }
    switch (static_cast<Opcode>(op)) {
      case Opcode::kSchema:
        if (auto s = detail::decode_schema(d)) {
          on_schema(*s, pos);
        } else {
          problem(pos, at + "bad record (" + d.error() + "), skipped");
        }
        break;
      case Opcode::kChannel:
        if (auto c = detail::decode_channel(d)) {
          on_channel(*c, pos);
        } else {
          problem(pos, at + "bad record (" + d.error() + "), skipped");
        }
        break;
      case Opcode::kMessage: {
        if (in_summary) {
          problem(pos, at + "Message in the summary section, skipped");
          break;
        }
        MessageView m;
        if (message(content, pos, m)) {
          on_message(m);
        } else {
          problem(pos, at + "shorter than its 22 fixed bytes, skipped");
        }
        break;
      }
      case Opcode::kChunk:
        if (in_summary) {
          problem(pos, at + "Chunk in the summary section, skipped");
        } else {
          chunk(pos, content);
        }
        break;
      case Opcode::kMetadata: {
        const std::string_view name = d.str();
        auto kv = d.string_map();
        if (!d.ok()) {
          problem(pos, at + "bad record (" + d.error() + "), skipped");
        } else if (!in_summary && h_.on_metadata) {
          h_.on_metadata(name, kv);
        }
        break;
      }
      case Opcode::kStatistics:
        if (in_summary) {
          if (auto s = detail::decode_statistics(d)) {
            result_.statistics = *s;
          } else {
            problem(pos, at + "bad record (" + d.error() + "), skipped");
          }
        }
        break;
      case Opcode::kChunkIndex:
        if (in_summary) {
          ++chunk_indexes;
          d.u64();
          d.u64();
          const std::uint64_t chunk_at = d.u64();
          if (!d.ok()) {
            problem(pos, at + "bad record (" + d.error() + ")");
          } else if (chunk_offsets_.count(chunk_at) == 0) {
            problem(pos, at + "points to offset " + std::to_string(chunk_at) +
                             ", where the data section has no Chunk");
          }
        }
        break;
      case Opcode::kHeader:
        problem(pos, at + "a second Header, skipped");
        break;
      case Opcode::kMessageIndex:
      case Opcode::kAttachment:
      case Opcode::kAttachmentIndex:
      case Opcode::kMetadataIndex:
      case Opcode::kSummaryOffset:
        break;  // not needed by a linear scan
      case Opcode::kDataEnd: {
        const std::uint32_t stored = d.u32();
        if (in_summary) {
          problem(pos, at + "a second Data End, skipped");
          break;
        }
        if (!d.ok()) {
          problem(pos, at + "bad record (" + d.error() + ")");
          data_crc_ok = false;
        } else if (stored != 0 && stored != data_crc) {
          problem(pos, at + "data section CRC mismatch (stored " + hex32(stored) + ", computed " +
                           hex32(data_crc) + ")");
          data_crc_ok = false;
        }
        in_summary = true;
        summary_start = next;
        break;
      }
      case Opcode::kFooter: {
        const std::uint64_t stored_start = d.u64();
        d.u64();  // summary_offset_start
        const std::uint32_t stored_crc = d.u32();
        stop = true;
        if (!d.ok()) {
          problem(pos, at + "bad record (" + d.error() + ")");
          break;
        }
        if (!in_summary) {
          problem(pos, at + "Footer without a Data End record before it");
          summary_start = pos;
        }
        if (stored_start != 0 && stored_start != summary_start) {
          problem(pos, at + "summary_start " + std::to_string(stored_start) +
                           ", but the summary section starts at " + std::to_string(summary_start));
        }
        summary_crc =
            crc32(std::string_view(content).substr(0, 16), crc32(prefix_view, summary_crc));
        if (stored_crc != 0 && stored_crc != summary_crc) {
          problem(pos, at + "summary CRC mismatch (stored " + hex32(stored_crc) + ", computed " +
                           hex32(summary_crc) + ")");
          summary_crc_ok = false;
        }
        // The trailing magic.
        const std::uint64_t rest = size - next;
        std::string tail;
        if (rest < kMagic.size()) {
          problem(next, "torn tail at offset " + std::to_string(next) +
                            ": trailing magic of 8 bytes, file ends at " + std::to_string(size));
        } else if (!f_.pread_all(next, kMagic.size(), tail) || tail != kMagic) {
          problem(next, "trailing magic at offset " + std::to_string(next) + " is " +
                            hex_bytes(tail) + ", expected " + hex_bytes(kMagic));
        } else {
          footer_ok = true;
          if (rest > kMagic.size()) {
            problem(next + kMagic.size(), std::to_string(rest - kMagic.size()) +
                                              " bytes after the trailing magic, ignored");
          }
        }
        break;
      }
      default: {
        auto [it, fresh] = unknown_.try_emplace(op, pos, 0);
        it->second.second += 1;
        (void)fresh;
        break;
      }
    }
    pos = next;
    result_.good_bytes = footer_ok ? size : pos;
    if (stop) break;
  }
  for (const auto& [op, first_count] : unknown_) {
    problem(first_count.first, opcode_name(op) + (op >= 0x80 ? " (private)" : " (unknown)") +
                                   " at offset " + std::to_string(first_count.first) +
                                   " skipped (" + std::to_string(first_count.second) +
                                   " such record(s))");
  }
  if (result_.statistics) {
    const Statistics& s = *result_.statistics;
    if (s.message_count != result_.messages) {
      problem(pos, "Statistics: " + std::to_string(s.message_count) + " messages in the summary, " +
                       std::to_string(result_.messages) + " read");
    }
    if (s.chunk_count != result_.chunks || s.chunk_count != chunk_indexes) {
      problem(pos, "Statistics: " + std::to_string(s.chunk_count) + " chunks in the summary, " +
                       std::to_string(chunk_indexes) + " Chunk Index records, " +
                       std::to_string(result_.chunks) + " chunks read");
    }
  }
  (void)summary_crc_ok;
  (void)data_crc_ok;
  result_.complete = footer_ok && result_.problems.empty();
  return result_;
}

}  // namespace

ReadResult Reader::read(const Handlers& h) {
  Scan scan(*impl_, h);
  return scan.run();
}

ReadResult recover(const std::string& in, const std::string& out, WriterOptions o) {
  Reader reader(in);
  Writer writer(out, std::move(o));
  std::vector<Problem> copy_problems;
  std::set<std::uint16_t> declared;
  Handlers h;
  h.on_schema = [&](const Schema& s) { writer.add_schema(s); };
  h.on_channel = [&](const Channel& c) {
    try {
      writer.add_channel(c);
      declared.insert(c.id);
    } catch (const std::invalid_argument& e) {
      copy_problems.push_back({0, std::string("recover: ") + e.what()});
    }
  };
  h.on_metadata = [&](std::string_view name, const std::map<std::string, std::string>& kv) {
    writer.add_metadata(name, kv);
  };
  std::set<std::uint16_t> noted;
  h.on_message = [&](const MessageView& m) {
    if (declared.count(m.channel_id) == 0) {
      if (noted.insert(m.channel_id).second) {
        copy_problems.push_back({m.offset, "recover: messages of channel " +
                                               std::to_string(m.channel_id) +
                                               " (no Channel record) not copied"});
      }
      return;
    }
    writer.write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data);
  };
  ReadResult result = reader.read(h);
  writer.close();
  for (auto& p : copy_problems) result.problems.push_back(std::move(p));
  return result;
}

}  // namespace alongside::mcap
