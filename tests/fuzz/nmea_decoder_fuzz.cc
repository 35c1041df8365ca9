// libFuzzer target for the AIVDM decoder (issue 7): bytes -> lines -> Decoder::feed with an
// advancing fake clock, and the bytes straight into decode_payload(). Invariants checked
// (a violation aborts, which libFuzzer reports as a crash):
//   - nothing crashes, hangs, leaks or trips ASan / UBSan;
//   - a decoded position is a fixed point of quantize(), re-encodes without error, and the
//     re-encoded sentence decodes to the same report;
//   - decoded static data re-encodes without error;
//   - the reject counters add up to the lines that gave neither a message nor a pending part.
// Built by tests/fuzz/run_fuzz.sh with clang and -fsanitize=fuzzer,address,undefined, outside
// the main (gcc) build.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "common/nmea/aivdm.h"

namespace {

using alongside::nmea::AisMessage;
using alongside::nmea::Decoder;
using alongside::nmea::Reject;

[[noreturn]] void fail(const char* what, std::string_view line) {
  std::fprintf(stderr, "invariant violated: %s\nline: %.*s\n", what, static_cast<int>(line.size()),
               line.data());
  std::abort();
}

void check_message(const AisMessage& m, std::string_view line) {
  if (m.position) {
    alongside::ais::PositionReport p = *m.position;
    p.source_time_ns = 0;
    if (!(alongside::nmea::quantize(p) == p))
      fail("decoded position not a quantize() fixed point", line);
    alongside::nmea::EncodeOptions e;
    e.class_a_type = m.type <= 3 ? m.type : 1;
    e.repeat = m.repeat;
    const auto lines = alongside::nmea::encode_position(p, e);
    if (!lines.ok()) fail("decoded position does not re-encode", line);
    Decoder d;
    const auto again = d.feed(lines.value().front(), 0);
    if (!again.message || !again.message->position || !(*again.message->position == p)) {
      fail("re-encoded position decodes differently", line);
    }
  }
  if (m.static_data) {
    const auto lines = alongside::nmea::encode_static(*m.static_data);
    if (!lines.ok()) fail("decoded static data does not re-encode", line);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);

  // Stateless payload decoding of the whole input, fill bits from its length.
  AisMessage direct;
  if (alongside::nmea::decode_payload(input, static_cast<int>(size % 7), direct) == Reject::kNone) {
    check_message(direct, input);
  }

  Decoder::Options options;
  options.fragment_timeout_ns = 2'000'000'000;
  options.max_pending = 4;  // small, so overflow is reachable
  Decoder decoder(options);
  std::int64_t now_ns = 0;
  std::uint64_t accepted = 0;
  std::size_t start = 0;
  while (start <= input.size()) {
    std::size_t end = input.find('\n', start);
    if (end == std::string_view::npos) end = input.size();
    const std::string_view line = input.substr(start, end - start);
    // The clock advances by 0-2.55 s per line, from the line's first byte.
    now_ns += line.empty()
                  ? 1'000'000
                  : static_cast<std::int64_t>(static_cast<unsigned char>(line[0])) * 10'000'000;
    const auto outcome = decoder.feed(line, now_ns);
    if (outcome.reject == Reject::kNone) ++accepted;
    if (outcome.message) {
      if (outcome.reject != Reject::kNone) fail("message with a reject", line);
      check_message(*outcome.message, line);
    }
    start = end + 1;
  }
  if (decoder.pending() > options.max_pending) fail("pending over max_pending", input);
  std::uint64_t line_rejects = 0;
  for (const std::uint64_t c : decoder.rejects()) line_rejects += c;
  // Every line is either accepted (message or pending part) or counted; dropped partial
  // messages are counted too, so the counters can only exceed the rejected lines.
  if (accepted + line_rejects < decoder.lines()) fail("a rejected line was not counted", input);
  return 0;
}
