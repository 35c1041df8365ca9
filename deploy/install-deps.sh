#!/usr/bin/env bash
# Installs every Debian 12 package Alongside needs to build, test, benchmark and run.
# Idempotent: installs only what is missing, and runs apt-get update only when it must.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git clang-format
  # math, logging, config, CLI, JSON
  libeigen3-dev libgeographiclib-dev libspdlog-dev libfmt-dev libprotobuf-dev protobuf-compiler
  nlohmann-json3-dev libcli11-dev
  # middleware (Fast DDS 2.9), used by the services
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # the fleet console's HTTP + Server-Sent Events server in alongside-monitor (cpp-httplib 0.11)
  libcpp-httplib-dev
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # gpsd's AIS decoder gpsdecode (Debian 12 ships it in gpsd-clients, not gpsd-tools), for the
  # NMEA codec's agreement test (tests/unit/nmea) and the gateway's process tests
  gpsd-clients
  # the NMEA decoder's fuzz target (tests/fuzz/run_fuzz.sh): clang with libFuzzer's runtime
  clang libclang-rt-14-dev
  # MCAP logs (common/mcap, issue 8): zlib's CRC-32 and zstd chunk compression
  zlib1g-dev libzstd-dev
  # figures
  gnuplot-nox
  # alongside-report's tests parse its SVG figures as XML (tests/unit/report; Fast DDS needs it too)
  libtinyxml2-dev
  # the network-level fault harness (tests/fault: network namespaces, veth, nftables)
  iproute2 nftables
  # the fleet console's browser tests and load measurement (tests/browser, tests/bench), headless
  chromium
)
# node and npm (the console's front-end libraries and the browser tests' playwright-core come
# from npm at build time): Debian's, unless an npm is on PATH already (a NodeSource or nvm
# install, which Debian's packages would conflict with).
if ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
