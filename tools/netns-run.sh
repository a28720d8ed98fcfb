#!/usr/bin/env bash
# Runs a command where UDP multicast (LCM, the udp host bus) cannot leave this machine.
# As root: inside a private network namespace whose only interface is loopback, with multicast
# on and a route for 224.0.0.0/4. Otherwise: as is (LCM and the host bus use ttl=0 on loopback).
# ARMCTL_IN_NETNS=1 marks that we are inside already.
set -euo pipefail
if [ "${ARMCTL_IN_NETNS:-0}" = 1 ]; then exec "$@"; fi
if [ "$(id -u)" -eq 0 ] && command -v unshare >/dev/null; then
    exec unshare -n env ARMCTL_IN_NETNS=1 bash -c '
        ip link set lo up multicast on &&
        ip route add 224.0.0.0/4 dev lo &&
        exec "$@"' netns-run "$@"
fi
echo "netns-run: not root: running on the host network (LCM and the udp bus use ttl=0)" >&2
exec "$@"
