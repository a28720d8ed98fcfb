#!/usr/bin/env bash
# make demo: the controller, the virtual plant and the monitor on one robot, in real time.
#   ROBOT=robots/<name> (default robots/two_link_planar)  LAW=<law> (default: the config's)
#   DEMO_SECONDS=<s> (default 10)  DEMO_BUS=<url> (default: socketcan:vcan0 if this kernel has
#   vcan, else the udp host bus)
# Records every LCM channel to build/logs/demo-<time>.lcm and ends with one summary line.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${ARMCTL_IN_NETNS:-0}" != 1 ]; then exec tools/netns-run.sh "$0" "$@"; fi

ROBOT="${ROBOT:-robots/two_link_planar}"
ROBOT="${ROBOT%/}"
CFG="$ROBOT/$(basename "$ROBOT").yaml"
SECS="${DEMO_SECONDS:-10}"
[ -f "$CFG" ] || { echo "demo: no robot config $CFG (ROBOT=$ROBOT; robots/ has: $(ls robots | tr '\n' ' '))" >&2; exit 2; }
URL='udpm://239.255.76.67:7667?ttl=0'

bus="${DEMO_BUS:-}"
if [ -z "$bus" ]; then
    if ip link show vcan0 >/dev/null 2>&1 || { [ "$(id -u)" -eq 0 ] && modprobe vcan 2>/dev/null &&
            ip link add dev vcan0 type vcan 2>/dev/null && ip link set up vcan0; }; then
        bus=socketcan:vcan0
    else
        bus=$(sed -n -E 's/^ *url: *"?(udp:[^" ]*)"?.*/\1/p' "$CFG" | head -1)
        bus="${bus:-udp:239.74.163.2:43113}"
    fi
fi
law_args=(); [ -n "${LAW:-}" ] && law_args=(--law "$LAW")

mkdir -p build/logs
log="build/logs/demo-$(date +%Y%m%d-%H%M%S).lcm"
pids=()
cleanup() { for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

echo "demo: robot $ROBOT, bus $bus, ${SECS} s, log $log"
lcm-logger --quiet --force --lcm-url="$URL&recv_buf_size=4194304" "$log" & pids+=($!)
# the plant stands in for drive hardware, which answers in microseconds: as root it gets a
# SCHED_FIFO priority below the controller's, so the OS does not make it late
rt=(); [ "$(id -u)" -eq 0 ] && command -v chrt >/dev/null && rt=(chrt -f 70)
"${rt[@]}" build/bin/armsim --config "$CFG" --bus "$bus" 2>build/logs/demo-armsim.log & sim=$!; pids+=($sim)
sleep 0.5
kill -0 "$sim" 2>/dev/null || { echo "demo: armsim did not start:" >&2; cat build/logs/demo-armsim.log >&2; exit 1; }
build/bin/armctl-top --lcm "$URL" --period 1 --duration "$((SECS + 5))" & top=$!; pids+=($top)
rc=0
build/bin/armctl --config "$CFG" --bus "$bus" "${law_args[@]}" --duration "$SECS" 2>build/logs/demo-armctl.log || rc=$?
kill -INT "$top" 2>/dev/null || true; wait "$top" 2>/dev/null || true
sleep 0.5
cleanup; trap - EXIT
cat build/logs/demo-armctl.log build/logs/demo-armsim.log
[ $rc -eq 0 ] || { echo "demo: armctl failed (exit $rc)" >&2; exit $rc; }
build/bin/armctl-report "$log" --prefix demo --bus "$bus" --duration "$SECS"
