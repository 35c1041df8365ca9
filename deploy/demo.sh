#!/usr/bin/env bash
# The main job on the embedded default scenarios: installs what is missing, builds, then
#  1. runs scenario t5.1 (thesis Table 5.1) closed loop in-process and prints the summary and
#     where the figures are (the offline twin), and
#  2. starts the default UNREP deployment, deploy/fleets/unrep.pbtxt, secured with DDS Security
#     (the build's development PKI, docs/security.md): alongside-leader (main
#     ship on the sine track), alongside-vessel (supply vessel 1 m abeam to starboard),
#     alongside-follower (observer-controller, output feedback: scenario t3.3) and
#     alongside-monitor (its live summary on this terminal) on Fast DDS, ten times faster than
#     real time for 300 scenario s (about 30 s), and prints where each process's log is; the
#     monitor serves the fleet console on http://127.0.0.1:8080/ meanwhile (the operator token
#     is printed; ALONGSIDE_DEMO_HTTP_PORT picks another port), while alongside-record writes
#     the voyage log (MCAP), and
#  3. makes the run report from that log (alongside-report: errors per phase, thrust, link,
#     plots).
# Ctrl-C stops the fleet cleanly. Extra arguments go to alongside-fleet (e.g. --log-dir DIR).
# ALONGSIDE_DEMO_DOMAIN picks the DDS domain (default 0, the deployment's).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ALONGSIDE_BUILD_DIR:-$root/build}"
out="$build/demo"

"$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "$(nproc)" --target alongside-sim alongside-leader alongside-vessel \
  alongside-follower alongside-monitor alongside-fleet alongside-record alongside-report

mkdir -p "$out"
echo "== in-process simulator: t5.1 =="
"$build/services/sim/alongside-sim" t5.1 \
  --summary-json - --csv "$out/t5.1.csv" --plot "$out/plots"
echo
echo "time series: $out/t5.1.csv"
echo "figures:     $out/plots/ (xy, errors, estimation, thrust; .png and .svg)"
echo

echo "== the fleet on Fast DDS: deploy/fleets/unrep.pbtxt (t3.3, time scale 10, 300 s) =="
# Secured (issue 9, docs/security.md): every process authenticates with the build's development
# PKI (made by deploy/security/make-pki.sh at build time) and the fleet's signed permissions.
echo "DDS Security: on (development PKI $build/security/dev-pki; docs/security.md)"
# The fleet console (issue 6, docs/console.md): alongside-monitor serves it on
# http://127.0.0.1:8080/ (ALONGSIDE_DEMO_HTTP_PORT) while the fleet runs; a fresh operator
# token for this run, through the environment (never on a command line).
export ALONGSIDE_OPERATOR_TOKEN="${ALONGSIDE_OPERATOR_TOKEN:-$(head -c 18 /dev/urandom | base64 | tr '+/' '-_')}"
echo "console: http://127.0.0.1:${ALONGSIDE_DEMO_HTTP_PORT:-8080}/   operator token: $ALONGSIDE_OPERATOR_TOKEN"
fleet_args=(--log-dir "$out/fleet-logs")
if [[ -n "${ALONGSIDE_DEMO_DOMAIN:-}" ]]; then fleet_args+=(--domain "$ALONGSIDE_DEMO_DOMAIN"); fi
deployment="$root/deploy/fleets/unrep.pbtxt"
if [[ -n "${ALONGSIDE_DEMO_HTTP_PORT:-}" ]]; then  # another port: a copy of the deployment
  deployment="$out/unrep.pbtxt"
  sed "s|\"--min-separation-m\", \"0.5\"|&, \"--http-port\", \"$ALONGSIDE_DEMO_HTTP_PORT\"|" \
    "$root/deploy/fleets/unrep.pbtxt" | sed "s|\.\./qos/|$root/deploy/qos/|" > "$deployment"
fi
"$build/services/fleet/alongside-fleet" "$deployment" "${fleet_args[@]}" "$@"
echo
echo "fleet logs: $out/fleet-logs/ (one file per process, and fleet.log)"
echo "voyage log: $out/fleet-logs/voyage.mcap (MCAP; opens in Foxglove; docs/recording.md)"
echo
echo "== the run report: alongside-report =="
if [[ -f "$out/fleet-logs/voyage.mcap" ]]; then
  "$build/services/report/alongside-report" "$out/fleet-logs/voyage.mcap" --out "$out/report"
  echo "report: $out/report/ (report.md, report.json, plots)"
else
  echo "no voyage log at $out/fleet-logs/voyage.mcap (another --log-dir?): run"
  echo "  $build/services/report/alongside-report <log_dir>/voyage.mcap --out <dir>"
fi
