#!/usr/bin/env bash
# Commands and fault reactions on the realtime clock, against the free-running plant:
#   e-stop -> torque off at once; enable -> bumpless hold; goal -> reached; the plant stalls
#   (SIGSTOP) -> no replies for more than bus.max_missed_ticks -> fault, torque off; a goal
#   while in fault is refused; SIGHUP -> clean stop (zero torque, drives out of motor mode).
# Checked from armctl-cmd's exit codes, armctl's summary line and the LCM log.
set -euo pipefail
cd "$(dirname "$0")/../.."
. tests/loop/lib.sh
CFG=robots/two_link_planar/two_link_planar.yaml
OUT=build/test/commands; mkdir -p "$OUT"
BUS=udp:239.74.163.8:43118
export PYTHONPATH="$PWD/build/gen/python"
log="$OUT/run.lcm"
fail() { echo "commands: FAIL: $*"; exit 1; }

plant_start "$log" "$CFG" "$BUS"             # free-running: its own 1 kHz clock
S=$PLANT_PID
build/bin/armctl --config "$CFG" --bus "$BUS" --duration 30 2>"$OUT/armctl.log" & C=$!
sleep 1.5
build/bin/armctl-cmd estop || fail "estop not accepted"
sleep 0.5
build/bin/armctl-cmd goal -1.0,0.5 --duration 1 && fail "a goal while e-stopped was accepted"
build/bin/armctl-cmd enable || fail "enable not accepted"
sleep 0.3
build/bin/armctl-cmd goal -1.0,0.5 --duration 1 || fail "goal not accepted"
build/bin/armctl-cmd goal 9.0,0.5 --duration 1 && fail "a goal outside the joint limits was accepted"
build/bin/armctl-cmd goal 2.9,-2.9 --duration 0.2 && fail "a goal beyond the drives' velocity range was accepted"
sleep 2
kill -STOP $S; sleep 0.3; kill -CONT $S           # the plant stalls for ~300 ticks
sleep 0.5
build/bin/armctl-cmd goal -1.2,0.4 --duration 1 && fail "a goal in fault was accepted"
kill -HUP $C
rc=0; wait $C || rc=$?
plant_stop
cat "$OUT/armctl.log"
[ $rc -eq 0 ] || fail "armctl exit $rc after SIGHUP"
grep -q 'stop=SIGHUP' "$OUT/armctl.log" || fail "no clean SIGHUP stop in the summary"

.venv/bin/python - "$log" <<'PYEOF'
import sys
import lcm
from armctl import event_t, joint_state_t
events, ticks = [], []
for e in lcm.EventLog(sys.argv[1], "r"):
    if e.channel == "ARMCTL_EVENT":
        events.append(event_t.decode(e.data).text)
    elif e.channel == "ARMCTL_STATE":
        ticks.append(joint_state_t.decode(e.data))
fails = []
def want(sub):
    if not any(sub in t for t in events):
        fails.append(f"no event containing {sub!r}")
for s in ["estop accepted", "state enabled -> estopped", "goal refused: e-stopped", "enable accepted",
          "state estopped -> enabled", "goal accepted", "goal refused: goal outside", "refused: goal too fast", "no reply for",
          "state enabled -> fault", "goal refused: not enabled", "state fault -> stopped"]:
    want(s)
# torque off in every e-stopped or faulted tick; the goal reached before the stall
off = [s for s in ticks if s.ctl_state in (3, 4)]
hot = [s for s in off if any(abs(x) > 0 for x in s.tau_cmd_Nm)]
if not off:
    fails.append("no e-stopped or faulted ticks logged")
if hot:
    fails.append(f"{len(hot)} e-stopped/faulted ticks sent torque, first {hot[0].tau_cmd_Nm} at tick {hot[0].tick}")
enabled = [s for s in ticks if s.ctl_state == 2]
reached = [s for s in enabled if abs(s.q_des_rad[0] + 1.0) < 1e-9 and abs(s.q_des_rad[1] - 0.5) < 1e-9]
err = max((max(abs(a - b) for a, b in zip(s.q_rad, s.q_des_rad)) for s in reached), default=None)
if not reached:
    fails.append("the goal (-1.0, 0.5) was never the held setpoint")
elif err > 0.02:
    fails.append(f"holding the goal with an error up to {err:.4f} rad")
print(f"commands: {len(events)} events, {len(off)} torque-off ticks (all at 0 N m: {not hot}), "
      f"goal held over {len(reached)} ticks with max error {err if err is None else round(err, 5)} rad")
for f in fails:
    print("commands: FAIL:", f)
sys.exit(1 if fails else 0)
PYEOF
