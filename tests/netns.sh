#!/bin/bash
# Runs a command inside a fresh private network namespace whose ONLY interface is loopback
# (multicast on, 224.0.0.0/4 routed to lo), so DDS traffic can never reach a real network.
# Every DDS process of one test must start inside ONE invocation so they can see each other.
#   usage: tests/netns.sh COMMAND [ARGS...]
# Fails (never falls back to the host network) when unshare is missing or not permitted.
set -u
if ! command -v unshare >/dev/null; then
  echo "netns.sh: unshare not found: refusing to run DDS tests on the host network" >&2
  exit 97
fi
exec unshare -n -- bash -c '
set -e
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
ifs=$(awk -F: "NR>2 {gsub(/ /,\"\",\$1); print \$1}" /proc/net/dev | tr "\n" " ")
if [ "$ifs" != "lo " ]; then
  echo "netns.sh: SAFETY: namespace has more than loopback: $ifs" >&2
  exit 99
fi
export BIMSCAN_IN_NETNS=1
unset BIMSCAN_ALLOW_HOST_NETWORK
set +e
exec "$@"' netns "$@"
