#pragma once
// MCAP (https://mcap.dev/spec, format version "0", magic 0x89 "MCAP0\r\n"): a writer and a
// crash-tolerant linear reader of the open log format of the robotics tools (issue 8), written
// here because Debian 12 ships no MCAP library. No DDS, no Protobuf, no logging: bytes in,
// bytes out; zlib for the CRC-32 of the spec, libzstd for chunk compression.
//
// Layout written by Writer (spec "File Structure"):
//   Magic | Header | { Schema | Channel | Metadata   (standalone, written at once)
//                    | Chunk + its Message Index records (one write() per chunk) }*
//   | Data End (data section CRC) | Summary: Schema* Channel* Statistics Chunk Index*
//   Metadata Index* | Summary Offset* | Footer (summary CRC) | Magic
// Crash safety: every record reaches the file whole in one write() (a chunk and its message
// indexes together), so after SIGKILL a file is a prefix of complete records plus at most
// one torn tail, and Reader recovers every message of every complete chunk before it.
// Not thread-safe: one thread per Writer / Reader.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace alongside::mcap {

/// The 8 magic bytes at the start and the end of every MCAP file (spec "Magic").
inline constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

/// Record opcodes (spec "Records").
enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Header", "Chunk", ... ; "opcode 0x42" for an unknown one.
std::string opcode_name(std::uint8_t opcode);

/// Chunk compression (spec Chunk.compression: "" or "zstd"; lz4 is neither written nor read).
enum class Compression { kNone, kZstd };

struct WriterOptions {
  /// Header.profile (spec "Profiles"): "" or e.g. "ros2"; Alongside writes "".
  std::string profile;
  /// Header.library.
  std::string library = "alongside";
  /// A chunk is written once its uncompressed records reach this many bytes (and on flush()).
  std::uint64_t chunk_bytes = 1 << 20;
  Compression compression = Compression::kZstd;
  /// fdatasync() after each chunk and each standalone record (durable against power loss,
  /// not only against a process crash).
  bool fsync = false;
  /// zstd compression level (1 fastest .. 19); used when compression is kZstd.
  int zstd_level = 3;
};

/// A failed open/write/fsync: "write failed file=F offset=N: No space left on device".
/// offset is where in the file the failed write began.
class IoError : public std::runtime_error {
 public:
  IoError(std::string what_op, std::string path, std::uint64_t offset, std::error_code ec);
  const std::string& path() const noexcept { return path_; }
  std::uint64_t offset() const noexcept { return offset_; }
  std::error_code error_code() const noexcept { return ec_; }

 private:
  std::string path_;
  std::uint64_t offset_;
  std::error_code ec_;
};

/// A file refused by Reader: "mcap: file=F offset=N: not an MCAP file (magic ...)".
class FormatError : public std::runtime_error {
 public:
  FormatError(std::string path, std::uint64_t offset, std::string reason);
  const std::string& path() const noexcept { return path_; }
  std::uint64_t offset() const noexcept { return offset_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string path_;
  std::uint64_t offset_;
  std::string reason_;
};

/// Spec "Schema" record. id 0 is reserved ("no schema"); Writer numbers schemas from 1.
struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
  friend bool operator==(const Schema&, const Schema&) = default;
};

/// Spec "Channel" record. schema_id 0: no schema. Writer numbers channels from 1.
struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
  friend bool operator==(const Channel&, const Channel&) = default;
};

/// Spec "Statistics" record (attachments are never written, so attachment_count is 0).
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  /// Earliest / latest Message.log_time, ns (0 / 0 when there are no messages).
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
  friend bool operator==(const Statistics&, const Statistics&) = default;
};

/// Writes one MCAP file. Every method that touches the file throws IoError on failure; a
/// failed chunk write is cut back off the file (ftruncate) and stays pending, so the file
/// stays a sequence of whole records and a later flush() may retry it.
/// Caller errors (unknown channel/schema id, use after close) throw std::invalid_argument /
/// std::logic_error.
class Writer {
 public:
  /// Creates/truncates path and writes magic + Header at once. Throws IoError.
  Writer(std::string path, WriterOptions o);
  Writer(Writer&&) noexcept;
  Writer& operator=(Writer&&) noexcept;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  /// close() if not closed; exceptions swallowed (call close() to see them).
  ~Writer();

  /// Writes a standalone Schema record now; returns its id (1, 2, ...).
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  /// Writes a standalone Channel record now; returns its id (1, 2, ...). schema_id 0 or one
  /// returned by add_schema.
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata);
  /// Declares a schema / channel under its given id (copying a file, re-declaring on
  /// rotation). The same id with the same content again is a no-op; with other content,
  /// std::invalid_argument.
  void add_schema(const Schema& s);
  void add_channel(const Channel& c);
  /// Writes a standalone Metadata record now (indexed in the summary).
  void add_metadata(std::string_view name, const std::map<std::string, std::string>& kv);
  /// Appends a Message record to the open chunk; writes the chunk when it reaches
  /// chunk_bytes. Times are ns (Alongside: since the Unix epoch).
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, std::string_view data);
  /// Writes the open chunk (+ its Message Index records) now, in one write(); no-op if empty.
  void flush();
  /// flush, Data End, summary section, summary offsets, Footer, magic. Idempotent.
  void close();

  const std::string& path() const;
  /// Bytes on disk (complete records only).
  std::uint64_t bytes_written() const;
  /// Messages in chunks on disk.
  std::uint64_t messages_written() const;
  /// Messages in the open chunk, not yet on disk.
  std::uint64_t messages_pending() const;
  /// Uncompressed bytes of the open chunk's records.
  std::uint64_t pending_bytes() const;
  /// An upper bound of the file's size if close() were called now (the open chunk counted
  /// uncompressed, or at zstd's bound).
  std::uint64_t projected_bytes() const;
  /// Earliest log time written to this file (pending included), if any message.
  std::optional<std::uint64_t> first_log_time_ns() const;
  bool closed() const;
  const std::vector<Schema>& schemas() const;
  const std::vector<Channel>& channels() const;
  /// The Statistics record close() writes (so far).
  Statistics statistics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A Writer that starts a new file <stem>_000.mcap, <stem>_001.mcap, ... when the current
/// one would exceed max_bytes once closed (checked before each message with
/// Writer::projected_bytes(), an upper bound: a file never exceeds max_bytes unless its one
/// first message does; with zstd files come out smaller) or when a message's
/// log time is max_duration_ns or more after the file's first. Each new file re-declares
/// every schema, channel and metadata record under the same ids, so each file stands alone.
class RotatingWriter {
 public:
  /// max_bytes 0: no size limit; max_duration_ns 0: no time limit. Opens <stem>_000.mcap.
  RotatingWriter(std::string path_stem, WriterOptions o, std::uint64_t max_bytes,
                 std::int64_t max_duration_ns);
  ~RotatingWriter();
  RotatingWriter(const RotatingWriter&) = delete;
  RotatingWriter& operator=(const RotatingWriter&) = delete;

  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata);
  void add_metadata(std::string_view name, const std::map<std::string, std::string>& kv);
  /// Rotates first when the limits say so (or when opening the next file failed before:
  /// retried). Throws IoError as Writer does, std::logic_error after close().
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, std::string_view data);
  void flush();
  /// Closes the current file (complete, with its summary). Idempotent.
  void close();

  /// Every file opened so far, in order (the current one last).
  std::vector<std::string> files() const;
  /// The current file's writer.
  const Writer& current() const;
  /// Totals over all files.
  std::uint64_t bytes_written() const;
  std::uint64_t messages_written() const;
  std::uint64_t messages_pending() const;

 private:
  void rotate();
  std::string file_name(std::size_t index) const;

  std::string stem_;
  WriterOptions options_;
  std::uint64_t max_bytes_;
  std::int64_t max_duration_ns_;
  std::unique_ptr<Writer> writer_;
  std::vector<std::string> files_;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata_;
  std::uint64_t bytes_closed_files_ = 0, messages_closed_files_ = 0;
  bool closed_ = false;
};

/// One message as the reader hands it over. data points into the reader's buffer: valid
/// during the on_message call only.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::string_view data;
  /// File offset of its Message record, or of the Chunk record that holds it.
  std::uint64_t offset = 0;
};

/// Something the reader could not use; reason names the record and what was wrong.
struct Problem {
  std::uint64_t offset = 0;
  std::string reason;
};

struct ReadResult {
  /// Footer, summary and trailing magic found, data and summary CRCs good, no problems.
  bool complete = false;
  std::vector<Problem> problems;
  /// Messages handed to on_message; chunks whose messages were handed over.
  std::uint64_t messages = 0, chunks = 0;
  /// End offset of the last whole record read: the good prefix of a torn file.
  std::uint64_t good_bytes = 0;
  /// The summary's Statistics record, when the summary was read.
  std::optional<Statistics> statistics;
  /// Header fields.
  std::string profile, library;
};

/// Callbacks; any may be empty. Each schema and channel is handed over once (the first time
/// it is seen, data section or chunk or summary), before any message that uses it when the
/// file is laid out as Writer writes it.
struct Handlers {
  std::function<void(const Schema&)> on_schema;
  std::function<void(const Channel&)> on_channel;
  std::function<void(const MessageView&)> on_message;
  std::function<void(std::string_view name, const std::map<std::string, std::string>&)> on_metadata;
};

/// Linear reader of one MCAP file.
class Reader {
 public:
  /// Opens path and checks magic and Header. The file's size is taken here: bytes appended
  /// later (a recorder still writing) are not seen, and its open chunk reads as a torn tail. Throws
  /// FormatError: missing/unreadable file, empty, not MCAP (offset 0: "not an MCAP file (magic 89
  /// 50 4e 47 ...)"), bad Header.
  explicit Reader(std::string path);
  ~Reader();
  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;

  /// Scans the data section in file order, then the summary. Never throws on file content
  /// (only what the handlers throw, and std::bad_alloc). Every record is length-checked;
  /// chunks are decompressed and CRC-checked and handed over whole or not at all; a
  /// torn/truncated tail ends the scan with a Problem "torn tail at offset N: <record> of L
  /// bytes, file ends at M"; a chunk with a bad CRC or bad compression is skipped with a
  /// Problem and the scan goes on; an unknown opcode is skipped (spec) with a Problem; the
  /// data section and summary CRCs are checked. May be called again (scans anew).
  ReadResult read(const Handlers& h);

  const std::string& path() const;
  std::uint64_t file_size() const;
  const std::string& profile() const;
  const std::string& library() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads in (as far as it is readable) and writes everything recovered (schemas, channels
/// under their ids, metadata, every message of every good chunk) to out as a complete file.
/// Returns the read result of in. Throws FormatError (in refused) or IoError (out).
ReadResult recover(const std::string& in, const std::string& out, WriterOptions o);

/// zlib CRC-32 (the spec's CRC), continued from crc.
std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0);

}  // namespace alongside::mcap
