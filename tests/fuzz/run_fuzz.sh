#!/usr/bin/env bash
# Builds and runs the AIVDM decoder's libFuzzer target (issue 7; tests/fuzz/nmea_decoder_fuzz.cc)
# with clang, -fsanitize=fuzzer,address,undefined, outside the main (gcc) build.
#
#   tests/fuzz/run_fuzz.sh [seconds=60] [work dir=build/fuzz]
#
# Exits non-zero on a crash, an invariant violation, a hang (> 5 s on one input), a leak or any
# sanitizer report (UBSan does not recover), or a failed build. The seed corpus is
# tests/fuzz/corpus (read only); new inputs go to <work dir>/corpus, crashes to <work dir>/.
# Needs clang-14 and libclang-rt-14-dev (libFuzzer's runtime); CXX_FUZZ overrides the compiler.
set -euo pipefail

seconds="${1:-60}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="${2:-$root/build/fuzz}"
cxx="${CXX_FUZZ:-clang++-14}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || (( seconds < 1 )); then
  echo "run_fuzz.sh: seconds must be a positive integer, got '$seconds'" >&2
  exit 2
fi
if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "run_fuzz.sh: $cxx not found (install clang-14 and libclang-rt-14-dev)" >&2
  exit 2
fi

mkdir -p "$work/corpus"
binary="$work/nmea_decoder_fuzz"
# The codec and the one alongside::ais source it needs (ais::validate, FieldError::message).
sources=(
  "$root/tests/fuzz/nmea_decoder_fuzz.cc"
  "$root/common/nmea/decode.cc"
  "$root/common/nmea/encode.cc"
  "$root/common/nmea/sentence.cc"
  "$root/common/ais/validate.cc"
)
echo "run_fuzz.sh: building $binary with $cxx"
"$cxx" -std=c++20 -O1 -g -fno-omit-frame-pointer \
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -I"$root" "${sources[@]}" -o "$binary"

echo "run_fuzz.sh: fuzzing for ${seconds} s"
log="$work/fuzz.log"
set +e
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
  "$binary" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -max_len=4096 \
    -dict="$root/tests/fuzz/nmea.dict" -print_final_stats=1 -artifact_prefix="$work/" \
    "$work/corpus" "$root/tests/fuzz/corpus" 2>&1 | tee "$log" | grep -E "^#[0-9]+[[:space:]]+(INITED|DONE)|ERROR|SUMMARY|invariant|stat::" 
status="${PIPESTATUS[0]}"
set -e
if (( status != 0 )); then
  echo "run_fuzz.sh: FAILED (exit $status); log: $log; artifacts in $work/" >&2
  exit 1
fi
if grep -qE "runtime error|ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)" "$log"; then
  echo "run_fuzz.sh: FAILED: sanitizer report in $log" >&2
  exit 1
fi
execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")"
rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")"
echo "run_fuzz.sh: OK, ${execs:-?} executions, ${rate:-?} exec/s, no crash, hang or sanitizer report"
