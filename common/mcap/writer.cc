// MCAP Writer and RotatingWriter (https://mcap.dev/spec: "File Structure", "Chunk",
// "Message Index", "Summary Section", "Summary Offset", "Footer"; CRCs are zlib CRC-32).
//
// One write() per record group keeps the file crash-consistent: magic + Header; each
// standalone Schema / Channel / Metadata; each Chunk with its Message Index records; Data End
// + summary + summary offsets + Footer + magic. A failed write is cut back off the file.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include "common/mcap/mcap.h"
#include "common/mcap/records.h"

namespace alongside::mcap {

namespace {

std::string io_message(const std::string& op, const std::string& path, std::uint64_t offset,
                       std::error_code ec) {
  return op + " failed file=" + path + " offset=" + std::to_string(offset) + ": " + ec.message();
}

}  // namespace

IoError::IoError(std::string what_op, std::string path, std::uint64_t offset, std::error_code ec)
    : std::runtime_error(io_message(what_op, path, offset, ec)),
      path_(std::move(path)),
      offset_(offset),
      ec_(ec) {}

struct ChunkIndexEntry {
  std::uint64_t start_time = 0, end_time = 0, chunk_offset = 0, chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct MetadataIndexEntry {
  std::uint64_t offset = 0, length = 0;
  std::string name;
};

struct Writer::Impl {
  std::string path;
  WriterOptions o;
  int fd = -1;
  bool closed = false;
  std::uint64_t offset = 0;  // bytes on disk (complete records)
  std::uint32_t data_crc = 0;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::map<std::uint16_t, std::size_t> schema_at, channel_at;  // id -> index
  std::uint16_t next_schema_id = 1, next_channel_id = 1;
  Statistics stats;  // of records on disk
  std::vector<ChunkIndexEntry> chunk_indexes;
  std::vector<MetadataIndexEntry> metadata_indexes;

  // The open chunk.
  std::string chunk;  // uncompressed records
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;
  std::map<std::uint16_t, std::uint64_t> chunk_counts;
  std::uint64_t chunk_messages = 0, chunk_start = 0, chunk_end = 0;
  std::uint64_t chunk_index_bytes = 0;  // Message Index records the open chunk will add
  std::uint64_t summary_bytes = 0;      // Schema, Channel, Chunk Index, Metadata Index records
  std::optional<std::uint64_t> first_log_time;

  std::string out;         // scratch for records being written
  std::string compressed;  // scratch
  ZSTD_CCtx* zstd = nullptr;

  ~Impl() {
    if (zstd != nullptr) ZSTD_freeCCtx(zstd);
    if (fd >= 0) ::close(fd);
  }

  // Writes bytes at the end of the file, whole, or throws IoError after cutting the partial
  // write back off (so the file stays complete records). data_crc covers the data section.
  void write_all(std::string_view bytes, bool data_section) {
    if (fd < 0) throw std::logic_error("mcap::Writer: " + path + " is closed");
    const std::uint64_t start = offset;
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0) {
        if (errno == EINTR) continue;
        const std::error_code ec(errno, std::system_category());
        if (done > 0) {
          // Best effort: a device such as /dev/full cannot be truncated.
          if (::ftruncate(fd, static_cast<off_t>(start)) == 0) {
            (void)::lseek(fd, static_cast<off_t>(start), SEEK_SET);
          }
        }
        throw IoError("write", path, start, ec);
      }
      if (n == 0) {
        throw IoError("write", path, start, std::make_error_code(std::errc::io_error));
      }
      done += static_cast<std::size_t>(n);
    }
    offset += bytes.size();
    if (data_section) data_crc = crc32(bytes, data_crc);
    if (o.fsync && ::fdatasync(fd) != 0 && errno != EINVAL) {
      throw IoError("fdatasync", path, start, std::error_code(errno, std::system_category()));
    }
  }

  void check_open(const char* what) const {
    if (closed)
      throw std::logic_error(std::string("mcap::Writer::") + what + ": " + path + " is closed");
  }

  void write_chunk() {
    if (chunk_messages == 0) return;
    out.clear();
    detail::Encoder e(out);
    const std::uint64_t chunk_offset = offset;
    std::string_view payload = chunk;
    std::string compression_name;
    if (o.compression == Compression::kZstd) {
      if (zstd == nullptr) zstd = ZSTD_createCCtx();
      compressed.resize(ZSTD_compressBound(chunk.size()));
      const std::size_t n = ZSTD_compressCCtx(zstd, compressed.data(), compressed.size(),
                                              chunk.data(), chunk.size(), o.zstd_level);
      if (ZSTD_isError(n)) {
        throw std::runtime_error("mcap::Writer: zstd compression failed for " + path + ": " +
                                 ZSTD_getErrorName(n));
      }
      compressed.resize(n);
      payload = compressed;
      compression_name = "zstd";
    }
    // Chunk (spec: message_start_time, message_end_time, uncompressed_size, uncompressed_crc,
    // compression, records as uint64-length-prefixed bytes).
    const auto at = e.begin_record(Opcode::kChunk);
    e.u64(chunk_start);
    e.u64(chunk_end);
    e.u64(chunk.size());
    e.u32(crc32(chunk));
    e.str(compression_name);
    e.u64(payload.size());
    e.raw(payload);
    e.end_record(at);
    const std::uint64_t chunk_length = out.size();
    ChunkIndexEntry ci;
    ci.start_time = chunk_start;
    ci.end_time = chunk_end;
    ci.chunk_offset = chunk_offset;
    ci.chunk_length = chunk_length;
    ci.compression = compression_name;
    ci.compressed_size = payload.size();
    ci.uncompressed_size = chunk.size();
    // Message Index per channel (spec: channel_id, Array<Tuple<log_time, offset>>, offsets
    // into the uncompressed records), sorted by log time (stable).
    for (auto& [channel_id, entries] : chunk_index) {
      std::stable_sort(entries.begin(), entries.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      ci.message_index_offsets[channel_id] = chunk_offset + out.size();
      const auto mi = e.begin_record(Opcode::kMessageIndex);
      e.u16(channel_id);
      e.u32(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [t, off] : entries) {
        e.u64(t);
        e.u64(off);
      }
      e.end_record(mi);
    }
    ci.message_index_length = out.size() - chunk_length;
    write_all(out, true);
    summary_bytes += chunk_index_record_bytes(ci.message_index_offsets.size(), compression_name);
    // On disk: account for it.
    chunk_indexes.push_back(std::move(ci));
    if (stats.message_count == 0) {
      stats.message_start_time = chunk_start;
      stats.message_end_time = chunk_end;
    } else {
      stats.message_start_time = std::min(stats.message_start_time, chunk_start);
      stats.message_end_time = std::max(stats.message_end_time, chunk_end);
    }
    stats.message_count += chunk_messages;
    stats.chunk_count += 1;
    for (const auto& [id, n] : chunk_counts) stats.channel_message_counts[id] += n;
    chunk.clear();
    chunk_index.clear();
    chunk_counts.clear();
    chunk_messages = 0;
    chunk_index_bytes = 0;
    if (chunk.capacity() > 4 * o.chunk_bytes + (1 << 16)) chunk.shrink_to_fit();
  }

  void do_close() {
    if (closed) return;
    write_chunk();
    out.clear();
    detail::Encoder e(out);
    // Data End (data_section_crc over every byte from the start of the file to here).
    const auto de = e.begin_record(Opcode::kDataEnd);
    e.u32(data_crc);
    e.end_record(de);
    const std::uint64_t summary_start = offset + out.size();
    struct Group {
      Opcode op;
      std::uint64_t start, length;
    };
    std::vector<Group> groups;
    auto group = [&](Opcode op, auto&& body) {
      const std::uint64_t start = offset + out.size();
      body();
      const std::uint64_t length = offset + out.size() - start;
      if (length > 0) groups.push_back({op, start, length});
    };
    group(Opcode::kSchema, [&] {
      for (const auto& s : schemas) detail::encode_schema(e, s);
    });
    group(Opcode::kChannel, [&] {
      for (const auto& c : channels) detail::encode_channel(e, c);
    });
    group(Opcode::kStatistics, [&] { detail::encode_statistics(e, statistics()); });
    group(Opcode::kChunkIndex, [&] {
      for (const auto& ci : chunk_indexes) {
        const auto at = e.begin_record(Opcode::kChunkIndex);
        e.u64(ci.start_time);
        e.u64(ci.end_time);
        e.u64(ci.chunk_offset);
        e.u64(ci.chunk_length);
        e.u32(static_cast<std::uint32_t>(ci.message_index_offsets.size() * 10));
        for (const auto& [id, off] : ci.message_index_offsets) {
          e.u16(id);
          e.u64(off);
        }
        e.u64(ci.message_index_length);
        e.str(ci.compression);
        e.u64(ci.compressed_size);
        e.u64(ci.uncompressed_size);
        e.end_record(at);
      }
    });
    group(Opcode::kMetadataIndex, [&] {
      for (const auto& mi : metadata_indexes) {
        const auto at = e.begin_record(Opcode::kMetadataIndex);
        e.u64(mi.offset);
        e.u64(mi.length);
        e.str(mi.name);
        e.end_record(at);
      }
    });
    const std::uint64_t summary_offset_start = offset + out.size();
    for (const auto& g : groups) {
      const auto at = e.begin_record(Opcode::kSummaryOffset);
      e.u8(static_cast<std::uint8_t>(g.op));
      e.u64(g.start);
      e.u64(g.length);
      e.end_record(at);
    }
    // Footer: summary_crc over the summary section start up to and including the Footer's
    // summary_offset_start field.
    e.u8(static_cast<std::uint8_t>(Opcode::kFooter));
    e.u64(20);
    e.u64(summary_start);
    e.u64(summary_offset_start);
    const std::size_t summary_in_out = static_cast<std::size_t>(summary_start - offset);
    e.u32(crc32(std::string_view(out).substr(summary_in_out, out.size() - summary_in_out)));
    e.raw(kMagic);
    write_all(out, false);
    if (o.fsync && ::fsync(fd) != 0 && errno != EINVAL) {
      throw IoError("fsync", path, offset, std::error_code(errno, std::system_category()));
    }
    const int fd_was = fd;
    fd = -1;
    closed = true;
    if (::close(fd_was) != 0 && errno != EINTR) {
      throw IoError("close", path, offset, std::error_code(errno, std::system_category()));
    }
  }

  static std::uint64_t chunk_index_record_bytes(std::size_t channels,
                                                std::string_view compression) {
    return detail::kRecordPrefix + 32 + 4 + 10 * channels + 8 + 4 + compression.size() + 16;
  }

  // An upper bound of the file's size if it were closed now.
  std::uint64_t projected_bytes() const {
    std::uint64_t n = offset;
    if (chunk_messages > 0) {
      const std::string_view compression = o.compression == Compression::kZstd ? "zstd" : "";
      const std::uint64_t body =
          o.compression == Compression::kZstd ? ZSTD_compressBound(chunk.size()) : chunk.size();
      n += detail::kRecordPrefix + 36 + 4 + compression.size() + 8 + body;
      n += chunk_index_bytes + chunk_index_record_bytes(chunk_index.size(), compression);
    }
    n += 13;  // Data End
    n += summary_bytes;
    n += detail::kRecordPrefix + 46 + 10 * channels.size();  // Statistics
    n += 5 * (detail::kRecordPrefix + 17);                   // Summary Offsets
    n += 29 + kMagic.size();                                 // Footer, magic
    return n;
  }

  Statistics statistics() const {
    Statistics s = stats;
    s.schema_count = static_cast<std::uint16_t>(schemas.size());
    s.channel_count = static_cast<std::uint32_t>(channels.size());
    s.metadata_count = static_cast<std::uint32_t>(metadata_indexes.size());
    return s;
  }

  void write_schema_record(const Schema& s) {
    out.clear();
    detail::Encoder e(out);
    detail::encode_schema(e, s);
    write_all(out, true);
    summary_bytes += out.size();
  }
  void write_channel_record(const Channel& c) {
    out.clear();
    detail::Encoder e(out);
    detail::encode_channel(e, c);
    write_all(out, true);
    summary_bytes += out.size();
  }
};

Writer::Writer(std::string path, WriterOptions o) : impl_(std::make_unique<Impl>()) {
  impl_->path = std::move(path);
  impl_->o = std::move(o);
  if (impl_->o.chunk_bytes == 0) impl_->o.chunk_bytes = 1;
  impl_->fd = ::open(impl_->path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl_->fd < 0) {
    throw IoError("open", impl_->path, 0, std::error_code(errno, std::system_category()));
  }
  std::string& out = impl_->out;
  out.assign(kMagic);
  detail::Encoder e(out);
  const auto at = e.begin_record(Opcode::kHeader);
  e.str(impl_->o.profile);
  e.str(impl_->o.library);
  e.end_record(at);
  impl_->write_all(out, true);
}

Writer::Writer(Writer&&) noexcept = default;
Writer& Writer::operator=(Writer&& other) noexcept {
  if (this != &other) {
    if (impl_) {
      try {
        impl_->do_close();
      } catch (...) {
      }
    }
    impl_ = std::move(other.impl_);
  }
  return *this;
}

Writer::~Writer() {
  if (!impl_) return;
  try {
    impl_->do_close();
  } catch (...) {
    // Swallowed by contract: call close() to see the error.
  }
}

std::uint16_t Writer::add_schema(std::string_view name, std::string_view encoding,
                                 std::string_view data) {
  impl_->check_open("add_schema");
  while (impl_->schema_at.count(impl_->next_schema_id) != 0) ++impl_->next_schema_id;
  if (impl_->next_schema_id == 0) throw std::length_error("mcap::Writer: out of schema ids");
  Schema s{impl_->next_schema_id, std::string(name), std::string(encoding), std::string(data)};
  add_schema(s);
  return s.id;
}

void Writer::add_schema(const Schema& s) {
  impl_->check_open("add_schema");
  if (s.id == 0) throw std::invalid_argument("mcap::Writer::add_schema: schema id 0 is reserved");
  if (auto it = impl_->schema_at.find(s.id); it != impl_->schema_at.end()) {
    if (impl_->schemas[it->second] == s) return;
    throw std::invalid_argument("mcap::Writer::add_schema: schema id " + std::to_string(s.id) +
                                " already declared as " + impl_->schemas[it->second].name);
  }
  impl_->write_schema_record(s);
  impl_->schema_at[s.id] = impl_->schemas.size();
  impl_->schemas.push_back(s);
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, std::string_view topic,
                                  std::string_view message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  impl_->check_open("add_channel");
  while (impl_->channel_at.count(impl_->next_channel_id) != 0) ++impl_->next_channel_id;
  if (impl_->next_channel_id == 0) throw std::length_error("mcap::Writer: out of channel ids");
  Channel c{impl_->next_channel_id, schema_id, std::string(topic), std::string(message_encoding),
            metadata};
  add_channel(c);
  return c.id;
}

void Writer::add_channel(const Channel& c) {
  impl_->check_open("add_channel");
  if (c.schema_id != 0 && impl_->schema_at.count(c.schema_id) == 0) {
    throw std::invalid_argument("mcap::Writer::add_channel: topic " + c.topic +
                                ": unknown schema id " + std::to_string(c.schema_id));
  }
  if (auto it = impl_->channel_at.find(c.id); it != impl_->channel_at.end()) {
    if (impl_->channels[it->second] == c) return;
    throw std::invalid_argument("mcap::Writer::add_channel: channel id " + std::to_string(c.id) +
                                " already declared for topic " + impl_->channels[it->second].topic);
  }
  impl_->write_channel_record(c);
  impl_->channel_at[c.id] = impl_->channels.size();
  impl_->channels.push_back(c);
}

void Writer::add_metadata(std::string_view name, const std::map<std::string, std::string>& kv) {
  impl_->check_open("add_metadata");
  std::string& out = impl_->out;
  out.clear();
  detail::Encoder e(out);
  const auto at = e.begin_record(Opcode::kMetadata);
  e.str(name);
  e.string_map(kv);
  e.end_record(at);
  const std::uint64_t offset = impl_->offset;
  impl_->write_all(out, true);
  impl_->metadata_indexes.push_back({offset, out.size(), std::string(name)});
  impl_->summary_bytes += detail::kRecordPrefix + 20 + name.size();
}

void Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, std::string_view data) {
  Impl& w = *impl_;
  w.check_open("write");
  if (w.channel_at.count(channel_id) == 0) {
    throw std::invalid_argument("mcap::Writer::write: unknown channel id " +
                                std::to_string(channel_id) + " (" + w.path + ")");
  }
  const std::uint64_t record_offset = w.chunk.size();
  detail::Encoder e(w.chunk);
  const auto at = e.begin_record(Opcode::kMessage);
  e.u16(channel_id);
  e.u32(sequence);
  e.u64(log_time_ns);
  e.u64(publish_time_ns);
  e.raw(data);
  e.end_record(at);
  auto& index = w.chunk_index[channel_id];
  if (index.empty()) w.chunk_index_bytes += detail::kRecordPrefix + 6;
  w.chunk_index_bytes += 16;
  index.emplace_back(log_time_ns, record_offset);
  w.chunk_counts[channel_id] += 1;
  if (w.chunk_messages == 0) {
    w.chunk_start = w.chunk_end = log_time_ns;
  } else {
    w.chunk_start = std::min(w.chunk_start, log_time_ns);
    w.chunk_end = std::max(w.chunk_end, log_time_ns);
  }
  w.chunk_messages += 1;
  w.first_log_time = w.first_log_time ? std::min(*w.first_log_time, log_time_ns) : log_time_ns;
  if (w.chunk.size() >= w.o.chunk_bytes) w.write_chunk();
}

void Writer::flush() {
  impl_->check_open("flush");
  impl_->write_chunk();
}

void Writer::close() { impl_->do_close(); }

const std::string& Writer::path() const { return impl_->path; }
std::uint64_t Writer::bytes_written() const { return impl_->offset; }
std::uint64_t Writer::messages_written() const { return impl_->stats.message_count; }
std::uint64_t Writer::messages_pending() const { return impl_->chunk_messages; }
std::uint64_t Writer::pending_bytes() const { return impl_->chunk.size(); }
std::uint64_t Writer::projected_bytes() const { return impl_->projected_bytes(); }
std::optional<std::uint64_t> Writer::first_log_time_ns() const { return impl_->first_log_time; }
bool Writer::closed() const { return impl_->closed; }
const std::vector<Schema>& Writer::schemas() const { return impl_->schemas; }
const std::vector<Channel>& Writer::channels() const { return impl_->channels; }
Statistics Writer::statistics() const { return impl_->statistics(); }

// --- RotatingWriter ------------------------------------------------------------------------

RotatingWriter::RotatingWriter(std::string path_stem, WriterOptions o, std::uint64_t max_bytes,
                               std::int64_t max_duration_ns)
    : stem_(std::move(path_stem)),
      options_(std::move(o)),
      max_bytes_(max_bytes),
      max_duration_ns_(max_duration_ns) {
  if (max_duration_ns_ < 0) {
    throw std::invalid_argument("mcap::RotatingWriter: max_duration_ns " +
                                std::to_string(max_duration_ns_) + " < 0");
  }
  files_.push_back(file_name(0));
  writer_ = std::make_unique<Writer>(files_.back(), options_);
}

RotatingWriter::~RotatingWriter() = default;  // Writer's destructor closes

std::string RotatingWriter::file_name(std::size_t index) const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%03zu.mcap", index);
  return stem_ + buf;
}

std::uint16_t RotatingWriter::add_schema(std::string_view name, std::string_view encoding,
                                         std::string_view data) {
  const std::uint16_t id = writer_->add_schema(name, encoding, data);
  schemas_.push_back(writer_->schemas().back());
  return id;
}

std::uint16_t RotatingWriter::add_channel(std::uint16_t schema_id, std::string_view topic,
                                          std::string_view message_encoding,
                                          const std::map<std::string, std::string>& metadata) {
  const std::uint16_t id = writer_->add_channel(schema_id, topic, message_encoding, metadata);
  channels_.push_back(writer_->channels().back());
  return id;
}

void RotatingWriter::add_metadata(std::string_view name,
                                  const std::map<std::string, std::string>& kv) {
  writer_->add_metadata(name, kv);
  metadata_.emplace_back(std::string(name), kv);
}

void RotatingWriter::rotate() {
  // Close the current file (a failure leaves everything as it was), then open the next one
  // and re-declare; only a file that opened and took its declarations joins files().
  if (!writer_->closed()) {
    writer_->close();
    bytes_closed_files_ += writer_->bytes_written();
    messages_closed_files_ += writer_->messages_written();
  }
  auto next = std::make_unique<Writer>(file_name(files_.size()), options_);
  for (const auto& s : schemas_) next->add_schema(s);
  for (const auto& c : channels_) next->add_channel(c);
  for (const auto& [name, kv] : metadata_) next->add_metadata(name, kv);
  files_.push_back(next->path());
  writer_ = std::move(next);
}

void RotatingWriter::write(std::uint16_t channel_id, std::uint32_t sequence,
                           std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                           std::string_view data) {
  if (closed_) throw std::logic_error("mcap::RotatingWriter::write: " + stem_ + " is closed");
  // A rotation that failed to open the next file is retried here.
  if (writer_->closed()) rotate();
  const Writer& w = *writer_;
  const bool has_messages = w.messages_written() + w.messages_pending() > 0;
  if (has_messages) {
    // The message record, its Message Index entry (+ a new Message Index record), its
    // channel in the Chunk Index, zstd's worst-case growth.
    const std::uint64_t record =
        detail::kRecordPrefix + 22 + data.size() + 16 + detail::kRecordPrefix + 6 + 10 +
        (options_.compression == Compression::kZstd ? data.size() / 128 + 64 : 0);
    const bool too_big = max_bytes_ > 0 && w.projected_bytes() + record > max_bytes_;
    const auto first = w.first_log_time_ns();
    const bool too_long = max_duration_ns_ > 0 && first && log_time_ns >= *first &&
                          log_time_ns - *first >= static_cast<std::uint64_t>(max_duration_ns_);
    if (too_big || too_long) rotate();
  }
  writer_->write(channel_id, sequence, log_time_ns, publish_time_ns, data);
}

void RotatingWriter::flush() { writer_->flush(); }
void RotatingWriter::close() {
  closed_ = true;
  if (!writer_->closed()) writer_->close();
}
std::vector<std::string> RotatingWriter::files() const { return files_; }
const Writer& RotatingWriter::current() const { return *writer_; }
std::uint64_t RotatingWriter::bytes_written() const {
  // After close() the current file's bytes are not yet in bytes_closed_files_.
  return bytes_closed_files_ + writer_->bytes_written();
}
std::uint64_t RotatingWriter::messages_written() const {
  return messages_closed_files_ + writer_->messages_written();
}
std::uint64_t RotatingWriter::messages_pending() const { return writer_->messages_pending(); }

}  // namespace alongside::mcap
