#!/usr/bin/env bash
# Bad input on the bus never reaches the law. The lockstep closed loop runs twice on a private
# udp group: once clean, once while python-can injects foreign IDs, wrong-length replies, replies
# from unknown drives and non-msgpack datagrams. Lockstep is deterministic, so with junk the
# plant must move exactly as without (every logged step identical), with zero missed feedback
# and counters that account for every injected frame.
set -euo pipefail
cd "$(dirname "$0")/../.."
. tests/loop/lib.sh
CFG=robots/two_link_planar/two_link_planar.yaml
OUT=build/test/bad_frames
mkdir -p "$OUT"
export PYTHONPATH="$PWD/build/gen/python"
PY=.venv/bin/python
GROUP=239.74.163.7; PORT=43117; BUS="udp:$GROUP:$PORT"

run() {   # $1 log, $2 inject seconds (0: none)
    plant_start "$1" "$CFG" "$BUS" --lockstep
    local J=""
    if [ "$2" != 0 ]; then $PY tests/loop/inject_junk.py "$GROUP" "$PORT" "$2" >"$1.inject" & J=$!; fi
    build/bin/armctl --config "$CFG" --bus "$BUS" --clock free --duration 6 --free-max-rate-hz 1000 2>"$1.armctl"
    [ -n "$J" ] && wait "$J"
    plant_stop
    cat "$1.armctl"
}
run "$OUT/clean.lcm" 0
run "$OUT/junk.lcm" 5
cat "$OUT/junk.lcm.inject" "$OUT/junk.lcm.armsim"
a=$(build/bin/armctl-report "$OUT/clean.lcm" --json | tail -1)
b=$(build/bin/armctl-report "$OUT/junk.lcm" --json | tail -1)
$PY - "$a" "$b" "$(cat "$OUT/junk.lcm.inject")" "$(cat "$OUT/junk.lcm.armsim")" "$OUT/clean.lcm" "$OUT/junk.lcm" <<'PYEOF'
import json, re, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
inj = dict((k, int(v)) for k, v in re.findall(r"(\w+)=(\d+)", sys.argv[3]))
fails = []
import lcm
from armctl import sim_truth_t
def truth(path):
    return {m.step: m.q_rad for m in (sim_truth_t.decode(e.data) for e in lcm.EventLog(path, "r") if e.channel == "ARMSIM_TRUTH")}
ta, tb = truth(sys.argv[5]), truth(sys.argv[6])
common = sorted(set(ta) & set(tb))
dq = max((abs(x - y) for k in common for x, y in zip(ta[k], tb[k])), default=float("inf"))
if len(common) < 5900 or dq > 1e-12:
    fails.append(f"the plant moved differently under junk: max |q_clean - q_junk| = {dq:.3g} rad over {len(common)} steps")
if b["missed_feedback"] != 0:
    fails.append(f"missed_feedback {b['missed_feedback']} under junk")
# the controller's filter sees foreign IDs (udp has no kernel filter) and unknown drives
want_filtered = inj["foreign"] + inj["unknown_drive"] + inj["extended"]
want_malformed = inj["wrong_len"] + inj["fd"] + inj["garbage"]
if b["frames_filtered"] != want_filtered:
    fails.append(f"frames_filtered {b['frames_filtered']}, injected {want_filtered} (foreign + unknown drive + extended)")
if b["frames_malformed"] != want_malformed:
    fails.append(f"frames_malformed {b['frames_malformed']}, injected {want_malformed} (wrong length + FD + garbage)")
if a["frames_filtered"] or a["frames_malformed"]:
    fails.append("the clean run counted dropped frames")
print(f"bad-frames: injected {inj}; controller dropped filtered={b['frames_filtered']} malformed={b['frames_malformed']}; "
      f"rms clean {a['rms_err_rad']:.9f} junk {b['rms_err_rad']:.9f}; plant identical step by step: "
      f"max |dq| = {dq:.3g} rad over {len(common)} steps")
for f in fails:
    print("bad-frames: FAIL:", f)
sys.exit(1 if fails else 0)
PYEOF
