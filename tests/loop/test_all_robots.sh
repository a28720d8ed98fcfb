#!/usr/bin/env bash
# Every shipped robot runs: its URDF builds a Bullet plant, its YAML drives armctl, and 10 s of
# its waypoints run in lockstep with zero missed feedback. The bound here is a smoke bound, not
# a performance claim: independent joint PID (kp = M_ii (20 rad/s)^2 from the model) without
# gravity or inertia feed-forward keeps every shipped arm within 0.05 rad RMS and 0.2 rad peak
# (measured 0.0025 to 0.017 rad RMS); a plant that falls, explodes or goes unstable is far
# outside it. The demo robot's tight, model-derived bound is test_closed_loop.sh's.
set -euo pipefail
cd "$(dirname "$0")/../.."
. tests/loop/lib.sh
OUT=build/test/all_robots
mkdir -p "$OUT"
BUS=udp:239.74.163.5:43115
fails=0
for dir in robots/*/; do
    r=$(basename "$dir")
    cfg="$dir$r.yaml"
    [ -f "$cfg" ] || { echo "all-robots: $r has no $r.yaml"; fails=$((fails + 1)); continue; }
    log="$OUT/$r.lcm"
    plant_start "$log" "$cfg" "$BUS" --lockstep
    rc=0
    build/bin/armctl --config "$cfg" --bus "$BUS" --clock free --duration 10 --free-max-rate-hz 4000 2>"$log.armctl" || rc=$?
    plant_stop
    if [ $rc -ne 0 ]; then
        echo "all-robots: FAIL: $r: armctl exit $rc"; cat "$log.armctl" "$log.armsim"; fails=$((fails + 1)); continue
    fi
    if ! build/bin/armctl-report "$log" --prefix "all-robots: $r" --max-rms 0.05 --max-err 0.2 --max-missed 0; then
        fails=$((fails + 1))
    fi
done
[ $fails -eq 0 ]
