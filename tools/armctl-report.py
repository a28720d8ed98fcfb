"""armctl-report: what a run did, from its LCM log (lcm-logger output).

Tracking error is measured on the plant's truth (ARMSIM_TRUTH) against the controller's
trajectory (ARMCTL_STATE q_des) while the controller is enabled:
  - lockstep runs: truth after physics step k is the state at controller tick k (both at k*dt),
    matched exactly by index;
  - free-running runs: q_des is interpolated at the truth sample's CLOCK_MONOTONIC time.
Loop counters (ticks, overruns, missed feedback) come from the last ARMCTL_STATS message.

  armctl-report LOG [--prefix demo] [--max-rms R] [--max-err E] [--max-missed N] [--json]
                    [--channels CH=HZ,...]
Prints one line "<prefix>: robot=... law=... bus=... duration_s=... ticks=... rms_err_rad=...
max_err_rad=... overruns=... missed_feedback=..."; with bounds, exits 1 when one is exceeded
(and says which).
"""
import argparse
import json
import math
import sys

import lcm
import numpy as np

from armctl import joint_state_t, loop_stats_t, sim_truth_t, status_t

STATE_ENABLED = 2


def read_log(path):
    state, truth, stats, status, counts, first, last = [], [], None, None, {}, {}, {}
    log = lcm.EventLog(path, "r")
    for ev in log:
        ch = ev.channel
        counts[ch] = counts.get(ch, 0) + 1
        first.setdefault(ch, ev.timestamp)
        last[ch] = ev.timestamp
        if ch == "ARMCTL_STATE":
            state.append(joint_state_t.decode(ev.data))
        elif ch == "ARMSIM_TRUTH":
            truth.append(sim_truth_t.decode(ev.data))
        elif ch == "ARMCTL_STATS":
            stats = loop_stats_t.decode(ev.data)
        elif ch == "ARMCTL_STATUS":
            s = status_t.decode(ev.data)
            if status is None or s.state == STATE_ENABLED or status.state != STATE_ENABLED:
                status = s
    rates = {}
    for ch, n in counts.items():
        span = (last[ch] - first[ch]) * 1e-6
        rates[ch] = (n - 1) / span if span > 0 and n > 1 else 0.0
    return state, truth, stats, status, counts, rates


def tracking_errors(state, truth):
    """Per-sample, per-joint error q_truth - q_des over the enabled part of the run."""
    if not state or not truth:
        return np.zeros((0, 0)), "none"
    n = state[0].n
    lockstep = truth[-1].lockstep
    enabled = state
    by_tick = {}
    for s in state:
        by_tick[s.tick] = s
    errs = []
    if lockstep:
        dt = truth[0].sim_t_s / truth[0].step if truth[0].step else 0.001
        for tr in truth:
            k = int(round(tr.sim_t_s / dt))
            s = by_tick.get(k)
            if s is None or s.ctl_state != STATE_ENABLED:
                continue
            errs.append([tr.q_rad[j] - s.q_des_rad[j] for j in range(n)])
        return np.array(errs), "lockstep"
    t_state = np.array([s.t_mono_ns for s in enabled], dtype=np.float64)
    active = np.array([s.ctl_state == STATE_ENABLED for s in enabled])
    qdes = np.array([s.q_des_rad for s in enabled])
    for tr in truth:
        t = float(tr.t_mono_ns)
        if t < t_state[0] or t > t_state[-1]:
            continue
        i = int(np.searchsorted(t_state, t))
        i = min(max(i, 1), len(t_state) - 1)
        if not (active[i - 1] and active[i]):
            continue
        w = (t - t_state[i - 1]) / max(t_state[i] - t_state[i - 1], 1.0)
        qd = qdes[i - 1] * (1 - w) + qdes[i] * w
        errs.append([tr.q_rad[j] - qd[j] for j in range(n)])
    return np.array(errs), "monotonic"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log")
    ap.add_argument("--prefix", default="report")
    ap.add_argument("--max-rms", type=float)
    ap.add_argument("--max-err", type=float)
    ap.add_argument("--max-missed", type=int)
    ap.add_argument("--duration", type=float, help="duration_s to print (default: from the ticks)")
    ap.add_argument("--bus", help="bus to print (default: from ARMCTL_STATUS)")
    ap.add_argument("--channels", help="CH=HZ,... each channel must be in the log at >= 0.9*HZ")
    ap.add_argument("--json", action="store_true", help="also print a JSON object with everything")
    a = ap.parse_args()

    try:
        state, truth, stats, status, counts, rates = read_log(a.log)
    except (IOError, OSError, ValueError) as e:
        print(f"{a.prefix}: cannot read LCM log {a.log}: {e}", file=sys.stderr)
        return 2
    problems = []
    if not state:
        problems.append("no ARMCTL_STATE in the log")
    if not truth:
        problems.append("no ARMSIM_TRUTH in the log")
    if stats is None:
        problems.append("no ARMCTL_STATS in the log")
    err, align = tracking_errors(state, truth)
    if err.size == 0 and not problems:
        problems.append("no enabled ticks to compare with the plant's truth")
    rms = float(np.sqrt(np.mean(err ** 2))) if err.size else float("nan")
    emax = float(np.max(np.abs(err))) if err.size else float("nan")
    rms_joint = [float(np.sqrt(np.mean(err[:, j] ** 2))) for j in range(err.shape[1])] if err.size else []
    ticks = stats.ticks if stats else (state[-1].tick + 1 if state else 0)
    rate = 1e9 / stats.period_ns if stats and stats.period_ns else 1000.0
    dur = a.duration if a.duration is not None else ticks / rate
    robot = status.robot if status else "?"
    law = status.law if status else "?"
    bus = a.bus or (status.bus if status else "?")
    overruns = stats.overruns if stats else -1
    missed = stats.missed_feedback if stats else -1
    print(f"{a.prefix}: robot={robot} law={law} bus={bus} duration_s={dur:g} ticks={ticks} "
          f"rms_err_rad={rms:.6f} max_err_rad={emax:.6f} overruns={overruns} missed_feedback={missed}")
    if a.max_rms is not None and not (rms <= a.max_rms):
        problems.append(f"rms_err_rad {rms:.6f} above the bound {a.max_rms}")
    if a.max_err is not None and not (emax <= a.max_err):
        problems.append(f"max_err_rad {emax:.6f} above the bound {a.max_err}")
    if a.max_missed is not None and not (0 <= missed <= a.max_missed):
        problems.append(f"missed_feedback {missed} above {a.max_missed}")
    if a.channels:
        for item in a.channels.split(","):
            ch, hz = item.split("=")
            got = rates.get(ch, 0.0)
            if got < 0.9 * float(hz):
                problems.append(f"channel {ch} at {got:.1f} Hz, expected {hz} Hz ({counts.get(ch, 0)} messages)")
    if a.json:
        print(json.dumps({"rms_err_rad": rms, "max_err_rad": emax, "rms_err_rad_per_joint": rms_joint,
                          "samples": int(err.shape[0]) if err.size else 0, "alignment": align,
                          "ticks": ticks, "overruns": overruns, "missed_feedback": missed,
                          "frames_rx": stats.frames_rx if stats else None,
                          "frames_tx": stats.frames_tx if stats else None,
                          "frames_filtered": stats.frames_filtered if stats else None,
                          "frames_malformed": stats.frames_malformed if stats else None,
                          "telemetry_dropped": stats.telemetry_dropped if stats else None,
                          "channels": counts, "rates_hz": rates}))
    for p in problems:
        print(f"{a.prefix}: FAIL: {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
