#!/bin/sh
# Removes what tests/fault/ (netns_harness) left behind: network namespaces named
# alongside-p<pid>n<seq>-<name> whose test process <pid> is gone (their veths and nft tables go
# with them), and any root-namespace nft table named alongside_p<pid>n... of a dead run.
# With --all, also those of live runs (do not use while fault tests run). Needs root.
#   tests/fault/cleanup.sh [--all]
set -eu
all=0
[ "${1:-}" = "--all" ] && all=1
dead() {  # dead NAME PREFIX: true if NAME is PREFIX<pid>n... and <pid> is not running
  pid=$(printf '%s\n' "$1" | sed -n "s/^$2\([0-9][0-9]*\)n.*/\1/p")
  [ -n "$pid" ] || return 1
  [ "$all" = 1 ] && return 0
  ! kill -0 "$pid" 2>/dev/null
}
removed=0
for ns in $(ip netns list | awk '{print $1}'); do
  if dead "$ns" alongside-p; then
    ip netns delete "$ns" && echo "removed netns $ns" && removed=$((removed + 1))
  fi
done
if command -v nft >/dev/null 2>&1; then
  nft list tables | while read -r _ family name; do
    if dead "$name" alongside_p; then
      nft delete table "$family" "$name" && echo "removed nft table $family $name"
    fi
  done
fi
echo "cleanup: $removed namespace(s) removed; left with the harness prefix:"
ip netns list | grep '^alongside-p' || echo "  none"
