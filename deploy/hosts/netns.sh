#!/usr/bin/env bash
# Network namespaces standing in for the hosts of a fleet (issue 10, docs/hosts.md).
#
#   sudo deploy/hosts/netns.sh up N     # alongside-h1 .. alongside-hN, 10.77.0.<i>/24
#   sudo deploy/hosts/netns.sh counters # packets and bytes the bridge forwarded between them
#   sudo deploy/hosts/netns.sh down     # removes every alongside-h* namespace, the bridge, nft
#   deploy/hosts/netns.sh profiles > deploy/hosts/alongside_profiles_udp.xml   # UDP only
#
# Each namespace alongside-h<i> has its loopback up and one veth, eth0, with 10.77.0.<i>/24, a
# route for multicast (224.0.0.0/4 via eth0, so that simple discovery's SPDP multicast to
# 239.255.0.1 leaves through it) and no default route. The other ends, alongside-v<i>, are ports
# of the Linux bridge alongside-br in the namespace this script runs in (no address on the
# bridge: the launching machine's own processes stay off this network). The bridge floods
# multicast (snooping off) and an nft table `bridge alongside_hosts` counts what it forwards
# from port to port: every byte one namespace sends to another crosses it (`counters`).
#
# Idempotent: `up` creates only what is missing (and re-applies addresses and routes), `down`
# removes whatever exists. Needs root (CAP_NET_ADMIN in the initial namespace: ip netns add,
# ip link, nft).
set -euo pipefail

readonly PREFIX="alongside-h"
readonly BRIDGE="alongside-br"
readonly VETH="alongside-v"
readonly SUBNET="10.77.0"
readonly NFT_TABLE="alongside_hosts"
readonly MAX_HOSTS=200

usage() {
  cat >&2 <<EOF
usage: $0 up N | down | counters | list
  up N      create namespaces ${PREFIX}1..${PREFIX}N (1..${MAX_HOSTS}) on bridge ${BRIDGE},
            addresses ${SUBNET}.<i>/24 (idempotent)
  down      remove every ${PREFIX}* namespace, the bridge and the nft table (idempotent)
  counters  "packets=P bytes=B": what the bridge forwarded between the namespaces so far
  list      the namespaces and their addresses
  profiles [SRC]  print SRC (deploy/qos/alongside_profiles.xml) with a UDP-only default
            participant (deploy/hosts/alongside_profiles_udp.xml is its output)
EOF
  exit 2
}

need_root() {
  if [[ $(id -u) -ne 0 ]]; then
    echo "$0: must run as root (network namespaces, veths, the bridge and nft need" \
      "CAP_NET_ADMIN): sudo $0 $*" >&2
    exit 1
  fi
  for tool in ip nft; do
    command -v "$tool" >/dev/null || {
      echo "$0: $tool not found (Debian packages iproute2, nftables)" >&2
      exit 1
    }
  done
}

link_exists() { ip link show "$1" >/dev/null 2>&1; }
netns_exists() { [[ -e "/run/netns/$1" ]]; }

up() {
  local n="$1"
  if ! [[ "$n" =~ ^[0-9]+$ ]] || ((n < 1 || n > MAX_HOSTS)); then
    echo "$0: up N: N must be 1..${MAX_HOSTS}, not '$n'" >&2
    exit 2
  fi
  if ! link_exists "$BRIDGE"; then
    ip link add "$BRIDGE" type bridge
  fi
  # Flood multicast to every port (no IGMP snooping: the namespaces send no reports).
  ip link set "$BRIDGE" type bridge mcast_snooping 0
  ip link set "$BRIDGE" up
  # br_netfilter, when loaded, hands bridged frames to the host's iptables FORWARD chain too: a
  # DROP policy there (Docker sets one) cuts the namespaces apart. Not changed here (a host-wide
  # setting); docs/hosts.md says what to do.
  if ! nft list table bridge "$NFT_TABLE" >/dev/null 2>&1; then
    nft -f - <<EOF
table bridge ${NFT_TABLE} {
  counter forwarded { }
  chain forward {
    type filter hook forward priority 0; policy accept;
    iifname "${VETH}*" oifname "${VETH}*" counter name forwarded
  }
}
EOF
  fi
  local i ns veth
  for ((i = 1; i <= n; ++i)); do
    ns="${PREFIX}${i}"
    veth="${VETH}${i}"
    netns_exists "$ns" || ip netns add "$ns"
    if ! link_exists "$veth"; then
      # A stale inner end (namespace kept, outer end gone) is removed with its pair.
      ip -n "$ns" link del eth0 2>/dev/null || true
      ip link add "$veth" type veth peer name eth0 netns "$ns"
    fi
    ip link set "$veth" master "$BRIDGE"
    ip link set "$veth" up
    ip -n "$ns" link set lo up
    ip -n "$ns" link set eth0 up
    ip -n "$ns" link set eth0 multicast on
    ip -n "$ns" addr replace "${SUBNET}.${i}/24" dev eth0
    ip -n "$ns" route replace 224.0.0.0/4 dev eth0
  done
  list
}

down() {
  local ns veth
  for ns in $(ip netns list | awk '{print $1}' | grep -E "^${PREFIX}[0-9]+$" || true); do
    ip netns del "$ns"
  done
  for veth in $(ip -o link show | awk -F': ' '{print $2}' | sed 's/@.*//' |
    grep -E "^${VETH}[0-9]+$" || true); do
    ip link del "$veth" 2>/dev/null || true
  done
  if link_exists "$BRIDGE"; then ip link del "$BRIDGE"; fi
  if nft list table bridge "$NFT_TABLE" >/dev/null 2>&1; then
    nft delete table bridge "$NFT_TABLE"
  fi
}

counters() {
  nft list counter bridge "$NFT_TABLE" forwarded 2>/dev/null |
    sed -n 's/.*packets \([0-9]*\) bytes \([0-9]*\).*/packets=\1 bytes=\2/p' | grep . || {
    echo "$0: no counters: run '$0 up N' first" >&2
    exit 1
  }
}

# The repository's profiles with the UDP-only participant as the default one (every fleet
# process creates `alongside_participant`; they have no option for another): shared memory
# (/dev/shm is the same in every namespace) would carry the samples between the "hosts" past the
# bridge. Written to stdout; deploy/hosts/alongside_profiles_udp.xml is its output, and
# fleet_systemd_test fails when it is stale.
profiles() {
  local here src
  here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
  src="${1:-$here/../qos/alongside_profiles.xml}"
  [[ -r "$src" ]] || {
    echo "$0: cannot read $src" >&2
    exit 1
  }
  awk '
    NR == FNR {  # first pass: the UDP-only participant, renamed
      if (index($0, "<participant profile_name=\"alongside_participant_udp\">")) {
        grab = 1
        sub(/<participant profile_name="alongside_participant_udp">/,
            "<participant profile_name=\"alongside_participant\" is_default_profile=\"true\">")
      }
      if (grab) udp = udp (udp == "" ? "" : "\n") $0
      if (grab && index($0, "</participant>")) grab = 0
      next
    }
    FNR == 1 && /^<\?xml/ {
      print
      print "<!-- GENERATED by deploy/hosts/netns.sh profiles from deploy/qos/alongside_profiles.xml:"
      print "     the same profiles, the default participant UDPv4 only (docs/hosts.md). Do not edit. -->"
      next
    }
    !done && index($0, "<participant profile_name=\"alongside_participant\" ") {
      skip = 1
      lead = $0
      sub(/<participant.*/, "", lead)
      n = split(udp, lines, "\n")
      # the first line keeps the indentation of the replaced one
      sub(/^[ \t]*/, lead, lines[1])
      for (i = 1; i <= n; ++i) print lines[i]
    }
    skip {
      if (index($0, "</participant>")) { skip = 0; done = 1 }
      next
    }
    { print }
  ' "$src" "$src"
}

list() {
  local ns
  for ns in $(ip netns list | awk '{print $1}' | grep -E "^${PREFIX}[0-9]+$" | sort -V || true); do
    echo "$ns $(ip -n "$ns" -4 -o addr show dev eth0 2>/dev/null | awk '{print $4}')"
  done
}

[[ $# -ge 1 ]] || usage
cmd="$1"
shift
case "$cmd" in
  up)
    [[ $# -eq 1 ]] || usage
    need_root "up" "$@"
    up "$1"
    ;;
  down)
    [[ $# -eq 0 ]] || usage
    need_root "down"
    down
    ;;
  counters)
    need_root "counters"
    counters
    ;;
  list)
    list
    ;;
  profiles)
    [[ $# -le 1 ]] || usage
    profiles "$@"
    ;;
  *) usage ;;
esac
