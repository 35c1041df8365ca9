#!/usr/bin/env bash
# Installs what is missing, builds everything and runs every test:
#   1. the RelWithDebInfo build: unit, scenario and integration tests, benchmark smoke runs;
#   2. an AddressSanitizer + UndefinedBehaviorSanitizer build of the unit tests;
#   3. the AIVDM decoder's libFuzzer target for ALONGSIDE_FUZZ_SECONDS (60) with clang.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ALONGSIDE_BUILD_DIR:-$root/build}"
jobs="${ALONGSIDE_JOBS:-$(nproc)}"

"$root/deploy/install-deps.sh"

echo "== build ($build)"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "$jobs"
# Shared-memory segments left by a killed Fast DDS process would confuse the DDS tests.
fastdds shm clean >/dev/null 2>&1 || true
echo "== tests"
ctest --test-dir "$build" -j "$jobs" --output-on-failure --timeout 600

echo "== sanitizer build ($build-asan): unit tests under ASan + UBSan"
cmake -S "$root" -B "$build-asan" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DALONGSIDE_SANITIZE=ON \
  -DALONGSIDE_BUILD_BENCHMARKS=OFF >/dev/null
# (The DDS process and runtime tests stay out: Debian's libfastrtps trips ASan's
# new-delete-type-mismatch check inside the library, in RTPSReader::~RTPSReader.)
cmake --build "$build-asan" -j "$jobs" --target model_test control_test config_test sim_test \
  manipulator_test ais_test dds_test scaled_clock_test leader_core_test vessel_core_test \
  follower_core_test follower_pairs_file_test monitor_core_test nmea_test mcap_test record_test \
  recorder_test security_identity_test
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$build-asan" -j "$jobs" -L unit --output-on-failure --timeout 600

echo "== fuzz: the AIVDM decoder under libFuzzer + ASan + UBSan (clang), bounded time"
"$root/tests/fuzz/run_fuzz.sh" "${ALONGSIDE_FUZZ_SECONDS:-60}" "$build/fuzz"
