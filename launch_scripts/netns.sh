#!/usr/bin/env bash
# Runs a command in a private network namespace whose only interface is loopback
# (with multicast, which DDS discovery needs), so no DDS traffic can leave the
# machine. Needs root (or user namespaces). Usage: launch_scripts/netns.sh CMD [ARGS...]
set -euo pipefail
[ $# -gt 0 ] || { echo "usage: $0 CMD [ARGS...]" >&2; exit 2; }
exec unshare -n -- sh -c '
    ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo || exit 1
    # Bigger socket buffers for image topics (per-namespace sysctls; best effort).
    sysctl -qw net.core.rmem_max=8388608 net.core.wmem_max=8388608 2>/dev/null || true
    exec "$@"' sh "$@"
