#!/usr/bin/env bash
# The main job on the embedded default scenario: installs what is missing, builds, and runs
# scenario t5.1 (thesis Table 5.1) closed loop; prints the summary and where the figures are.
# Until the DDS services exist this is the single-process simulator.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ALONGSIDE_BUILD_DIR:-$root/build}"
out="$build/demo"

"$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" --target alongside-sim -j "$(nproc)"

mkdir -p "$out"
"$build/services/sim/alongside-sim" t5.1 \
  --summary-json - --csv "$out/t5.1.csv" --plot "$out/plots" "$@"
echo
echo "time series: $out/t5.1.csv"
echo "figures:     $out/plots/ (xy, errors, estimation, thrust; .png and .svg)"
