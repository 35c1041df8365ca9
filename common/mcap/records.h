#pragma once
// Internal: little-endian serialization of MCAP records (https://mcap.dev/spec "Serialization":
// integers little-endian, String = uint32 byte length + UTF-8, Bytes = uint32 length + bytes,
// Map / Array = uint32 byte length + entries, record = opcode uint8 + length uint64 + content).

#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "common/mcap/mcap.h"

namespace alongside::mcap::detail {

/// Size of a record's opcode + length prefix.
inline constexpr std::uint64_t kRecordPrefix = 9;

/// Appends little-endian fields to a byte string.
class Encoder {
 public:
  explicit Encoder(std::string& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(std::string_view s) { out_.append(s); }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s);
  }
  void string_map(const std::map<std::string, std::string>& m);
  /// Opens a record: writes the opcode and a length placeholder; end_record() fills it in.
  std::size_t begin_record(Opcode op) {
    u8(static_cast<std::uint8_t>(op));
    const std::size_t at = out_.size();
    u64(0);
    return at;
  }
  void end_record(std::size_t at) {
    const std::uint64_t len = out_.size() - at - 8;
    for (int i = 0; i < 8; ++i) out_[at + i] = static_cast<char>((len >> (8 * i)) & 0xFF);
  }
  std::string& out() { return out_; }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  }
  std::string& out_;
};

/// Reads little-endian fields from a byte range; every read is bounds-checked and a failed
/// one leaves ok() false (and returns zero / empty) instead of reading past the end.
class Decoder {
 public:
  explicit Decoder(std::string_view in) : in_(in) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string_view raw(std::uint64_t n) {
    if (!ok_ || n > in_.size() - pos_) {
      fail(n);
      return {};
    }
    std::string_view s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::string_view str() { return raw(u32()); }
  std::map<std::string, std::string> string_map();
  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return in_.size() - pos_; }
  bool ok() const { return ok_; }
  /// "needs N bytes at content offset P, record has R" for the first failed read.
  const std::string& error() const { return error_; }

 private:
  std::uint64_t le(int n) {
    if (!ok_ || static_cast<std::size_t>(n) > in_.size() - pos_) {
      fail(static_cast<std::uint64_t>(n));
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in_[pos_ + i])) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  void fail(std::uint64_t n);
  std::string_view in_;
  std::size_t pos_ = 0;
  bool ok_ = true;
  std::string error_;
};

std::uint64_t read_le64(const char* p);

// Record bodies (content only, without the 9-byte prefix), shared by writer and reader.
void encode_schema(Encoder& e, const Schema& s);
void encode_channel(Encoder& e, const Channel& c);
void encode_statistics(Encoder& e, const Statistics& s);
std::optional<Schema> decode_schema(Decoder& d);
std::optional<Channel> decode_channel(Decoder& d);
std::optional<Statistics> decode_statistics(Decoder& d);

}  // namespace alongside::mcap::detail
