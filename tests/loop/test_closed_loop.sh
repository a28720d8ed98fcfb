#!/usr/bin/env bash
# Closed loop on the udp host bus: armsim --lockstep + armctl --clock free track the demo
# trajectory for 10 s of simulated time. Checks, from the LCM log (lcm-logger, every channel):
#   - tracking error of the plant's truth within [0.5, 1.5] x the linear-model prediction from
#     the gains (tests/loop/closed_loop_bound.py explains the bound);
#   - zero missed feedback, every tick present, each telemetry channel at its rate;
#   - two runs give the same error to 1e-12 (lockstep is deterministic).
set -euo pipefail
cd "$(dirname "$0")/../.."
. tests/loop/lib.sh
ROBOT=robots/two_link_planar      # the bound's model is this arm's closed form (Example 3.2-2)
CFG="$ROBOT/$(basename "$ROBOT").yaml"
URDF="$ROBOT/$(basename "$ROBOT").urdf"
OUT=build/test/closed_loop
mkdir -p "$OUT"
export PYTHONPATH="$PWD/build/gen/python"
PY=.venv/bin/python

run() {   # $1: log file; $2: bus
    local log="$1" bus="$2"
    plant_start "$log" "$CFG" "$bus" --lockstep
    if ! build/bin/armctl --config "$CFG" --bus "$bus" --clock free --duration 10 --free-max-rate-hz 4000 2>"$log.armctl"; then
        echo "armctl failed:"; cat "$log.armctl"; plant_stop; return 1
    fi
    cat "$log.armctl"
    plant_stop
    cat "$log.armsim"
}

run "$OUT/run1.lcm" udp:239.74.163.2:43113
pred=$($PY tests/loop/closed_loop_bound.py "$OUT/run1.lcm" "$CFG" "$URDF")
echo "model: $pred"
prms=$(sed -E 's/.*predicted_rms_rad=([^ ]+).*/\1/' <<<"$pred")
pmax=$(sed -E 's/.*predicted_max_rad=([^ ]+).*/\1/' <<<"$pred")
hi=$($PY -c "print(1.5 * $prms)"); himax=$($PY -c "print(1.5 * $pmax)")
rep=$(build/bin/armctl-report "$OUT/run1.lcm" --prefix closed-loop --max-rms "$hi" --max-err "$himax" --max-missed 0 \
      --channels ARMCTL_STATE=1000,ARMSIM_TRUTH=1000,ARMCTL_STATS=9,ARMCTL_STATUS=9 --json --duration 10)
echo "$rep" | head -1
json=$(echo "$rep" | tail -1)
$PY - "$json" "$prms" <<'PYEOF'
import json, sys
r = json.loads(sys.argv[1]); prms = float(sys.argv[2])
fails = []
if r["rms_err_rad"] < 0.5 * prms:
    fails.append(f"rms_err_rad {r['rms_err_rad']:.6f} is below half the model's {prms:.6f}: the loop is not the one modelled")
if r["ticks"] != 10000:
    fails.append(f"{r['ticks']} ticks, expected 10000")
# armctl publishes every tick (its ring dropped none: telemetry_dropped); lcm-logger itself may
# lose a few messages on a loaded machine, so the log must hold 99.5 % of them
if r["telemetry_dropped"] != 0:
    fails.append(f"armctl's telemetry ring dropped {r['telemetry_dropped']} samples")
if r["channels"].get("ARMCTL_STATE", 0) < 9950:
    fails.append(f"{r['channels'].get('ARMCTL_STATE')} ARMCTL_STATE messages in the log, expected 10000")
if r["samples"] < 9900:
    fails.append(f"only {r['samples']} truth samples matched to ticks")
if r["frames_malformed"] or r["frames_filtered"]:
    fails.append(f"frames dropped: malformed={r['frames_malformed']} filtered={r['frames_filtered']}")
for f in fails:
    print("closed-loop: FAIL:", f)
print(f"closed-loop: rms {r['rms_err_rad']:.6f} rad (model {prms:.6f}, bound {1.5 * prms:.6f}), "
      f"max {r['max_err_rad']:.6f} rad, per joint {['%.6f' % x for x in r['rms_err_rad_per_joint']]}")
sys.exit(1 if fails else 0)
PYEOF

# determinism: a second lockstep run on another group gives the same plant trajectory, step by
# step (compared on the steps both logs hold: lcm-logger may drop a message under load)
run "$OUT/run2.lcm" udp:239.74.163.3:43114 >/dev/null
$PY - "$OUT/run1.lcm" "$OUT/run2.lcm" <<'PYEOF'
import sys
import lcm
from armctl import sim_truth_t
def truth(path):
    return {m.step: m.q_rad for m in (sim_truth_t.decode(e.data) for e in lcm.EventLog(path, "r") if e.channel == "ARMSIM_TRUTH")}
a, b = truth(sys.argv[1]), truth(sys.argv[2])
common = sorted(set(a) & set(b))
d = max((abs(x - y) for k in common for x, y in zip(a[k], b[k])), default=float("inf"))
print(f"closed-loop: determinism: {len(common)} steps in both runs, max |q1 - q2| = {d:.3g} rad")
sys.exit(0 if len(common) >= 9900 and d < 1e-12 else 1)
PYEOF
