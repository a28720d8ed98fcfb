#!/usr/bin/env python3
"""Judges one HIL run (tests/hil/run-loop.sh's results dir) on the host, and prints one line:

  hil: kernel=<v> bus=socketcan:vcan0 ticks=<n> rms_err_rad=<x> max_err_rad=<y> frames=<n>
       foreign_frames_dropped=<n> lcm_channels=<n>

or, when any check fails, "hil: FAIL check=<name>: <why>" for each, then the same line
starting "hil: FAILED" with failed=<names>, and exit status 1.

Checks:
  run       armctl exited 0 after exactly --ticks ticks (its final counters), the plant ran to
            the end; in the VM: no network device but lo and vcan0
  ticks     ARMCTL_STATE holds every tick 0..ticks-1 once (sorted: loopback may reorder)
  feedback  zero missed feedback (ARMCTL_STATS, armctl's final counters, feedback_fresh)
  tracking  tools/armctl-report (lockstep truth vs trajectory) within the closed-loop test's
            bound (--model-bound: 0.5x..1.5x tests/loop/closed_loop_bound.py's prediction)
  ids       candump holds exactly the configured command and reply IDs plus the injected ones
  frames    one command per joint per tick (+ the shutdown's zero torque), ENTER/EXIT, a reply
            to every frame, at most one frame in flight per joint (lockstep), frames_tx matches
  decode    candump's commands, decoded by armctl-candecode (hal/mit.c), are what ARMCTL_STATE
            says was sent: kp = kd = 0, t_ff = tau_cmd_Nm within one 12-bit quantum
  foreign   every injected frame is on the bus during the run and none reached the controller:
            frames_rx = the reply frames on the bus, frames_filtered = malformed = 0, and the
            kernel lists an exact filter on each reply ID
  lcm       every telemetry channel at its rate (STATE per tick, TRUTH per step, STATS per
            stats_period_ms of wall time, STATUS at >= 10 Hz wall, EVENT present)
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
from collections import Counter, defaultdict

STATE_ENABLED = 2
CHANNELS = ["ARMCTL_STATE", "ARMCTL_STATS", "ARMCTL_STATUS", "ARMCTL_EVENT", "ARMSIM_TRUTH"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=".")
    ap.add_argument("--out", required=True, help="results dir of run-loop.sh")
    ap.add_argument("--config", required=True)
    ap.add_argument("--ticks", type=int, required=True)
    ap.add_argument("--max-rms", type=float, default=None,
                    help="rms tracking bound [rad] (hil.sh passes the closed-loop test's)")
    ap.add_argument("--max-err", type=float, default=None, help="max tracking error bound [rad]")
    ap.add_argument("--model-bound", action="store_true",
                    help="the closed-loop test's bound: 0.5x..1.5x the rms (and <= 1.5x the max) that"
                         " tests/loop/closed_loop_bound.py predicts from the gains along this run's trajectory")
    a = ap.parse_args()
    root = os.path.abspath(a.root)
    sys.path.insert(0, os.path.join(root, "build", "gen", "python"))
    import lcm  # noqa: E402
    from armctl import joint_state_t, loop_stats_t, status_t, event_t, sim_truth_t  # noqa: E402

    fails = []

    def fail(check, why):
        fails.append(check)
        print(f"hil: FAIL check={check}: {why}")

    out = a.out
    info = {}
    try:
        with open(os.path.join(out, "info.txt")) as f:
            for line in f:
                if "=" in line:
                    k, v = line.rstrip("\n").split("=", 1)
                    info[k] = v
    except OSError as e:
        print(f"hil: FAIL check=run: no results from the run ({e})")
        return 1
    kernel = info.get("kernel", "?")

    # armctl's last stderr line: the final counters (after shutdown, unlike ARMCTL_STATS)
    final = {}
    try:
        with open(os.path.join(out, "armctl.log"), errors="replace") as f:
            for line in f:
                if line.startswith("armctl: robot="):
                    final = dict(kv.split("=", 1) for kv in line.split()[1:] if "=" in kv)
    except OSError:
        pass

    # --- run ---------------------------------------------------------------------------
    if not final:
        fail("run", f"armctl printed no final counters (see {out}/armctl.log)")
    elif final.get("stop") != "duration" or final.get("ticks") != str(a.ticks):
        fail("run", f"armctl stopped by {final.get('stop')} after {final.get('ticks')} ticks, not {a.ticks}")
    if info.get("armctl_rc") != "0":
        fail("run", f"armctl exited {info.get('armctl_rc')} (see {out}/armctl.log)")
    iface = info.get("iface", "vcan0")
    plant = info.get("plant", "armsim")
    if plant == "armsim" and info.get("armsim_alive_at_end") != "1":
        fail("run", f"armsim was not running at the end (see {out}/armsim.log)")
    if os.path.exists(os.path.join(out, "vm")):
        devs = set(info.get("netdevs", "").split())
        if devs != {"lo", "vcan0"}:
            fail("run", f"the VM has network devices {sorted(devs)}; only lo and vcan0 are allowed")

    # --- joints and IDs ---------------------------------------------------------------
    dec_bin = os.path.join(root, "build", "bin", "armctl-candecode")
    joints = []
    for line in subprocess.run([dec_bin, "--config", a.config, "--info"], check=True,
                               capture_output=True, text=True).stdout.splitlines():
        j, name, cid, rid, quantum, tmax = line.split("\t")
        joints.append(dict(j=int(j), name=name, cmd=int(cid, 16), reply=int(rid, 16),
                           quantum=float(quantum), tmax=float(tmax)))
    nj = len(joints)

    # --- LCM log ------------------------------------------------------------------------
    types = {"ARMCTL_STATE": joint_state_t, "ARMCTL_STATS": loop_stats_t, "ARMCTL_STATUS": status_t,
             "ARMCTL_EVENT": event_t, "ARMSIM_TRUTH": sim_truth_t}
    msgs = defaultdict(list)
    undecodable = Counter()
    lcmlog = os.path.join(out, "hil.lcmlog")
    if not os.path.exists(lcmlog) or os.path.getsize(lcmlog) == 0:
        fail("lcm", "the LCM log is empty or missing")
    else:
        for ev in lcm.EventLog(lcmlog, "r"):
            t = types.get(ev.channel)
            if t is None:
                msgs[ev.channel].append(None)
                continue
            try:
                msgs[ev.channel].append(t.decode(ev.data))
            except Exception:  # noqa: BLE001 - counted, reported below
                undecodable[ev.channel] += 1
    for ch, n in undecodable.items():
        fail("lcm", f"{n} messages on {ch} do not decode as {types[ch].__name__}")
    state = msgs.get("ARMCTL_STATE", [])
    stats = sorted(msgs.get("ARMCTL_STATS", []), key=lambda m: m.t_mono_ns)
    truth = msgs.get("ARMSIM_TRUTH", [])

    # --- ticks ---------------------------------------------------------------------------
    # LCM over loopback may deliver out of order (per-CPU backlog queues): judge by tick
    reordered = sum(1 for x, y in zip(state, state[1:]) if y.tick < x.tick)
    if reordered:
        print(f"hil: note: {reordered} ARMCTL_STATE messages arrived out of order (loopback); sorted by tick")
    state.sort(key=lambda m: m.tick)
    truth.sort(key=lambda m: m.step)
    dups = len(state) - len({s.tick for s in state})
    if dups:
        fail("ticks", f"{dups} ARMCTL_STATE ticks published twice")
    ticks = [s.tick for s in state]
    dec = 1
    if len(ticks) >= 2:
        steps = Counter(b - a_ for a_, b in zip(ticks, ticks[1:]))
        dec = steps.most_common(1)[0][0]
        if len(steps) != 1 or dec <= 0:
            lost = sum((st - dec) // dec * n for st, n in steps.items() if st > dec)
            sent = "the controller dropped none" if stats and stats[-1].telemetry_dropped == 0 else \
                f"the controller's ring dropped {stats[-1].telemetry_dropped if stats else '?'}"
            fail("ticks", f"ARMCTL_STATE lost {lost} messages between publisher and log ({sent});"
                          f" gaps {dict(steps)}")
    n_ticks = (ticks[-1] + 1) if ticks else 0
    if not ticks or ticks[0] != 0 or n_ticks < a.ticks - dec + 1 or n_ticks > a.ticks:
        fail("ticks", f"ARMCTL_STATE covers ticks {ticks[:1]}..{ticks[-1:]} ({len(ticks)} messages),"
                      f" expected 0..{a.ticks - 1} every {dec}")

    # --- feedback ---------------------------------------------------------------------------
    if not stats:
        fail("feedback", "no ARMCTL_STATS message")
    elif stats[-1].missed_feedback != 0:
        fail("feedback", f"ARMCTL_STATS missed_feedback={stats[-1].missed_feedback}")
    if final and final.get("missed_feedback") != "0":
        fail("feedback", f"armctl's final missed_feedback={final.get('missed_feedback')}")
    stale = [s.tick for s in state if not all(s.feedback_fresh)]
    if stale:
        fail("feedback", f"{len(stale)} ticks without fresh feedback on every joint, first at tick {stale[0]}")

    # --- tracking: the lead's evaluator (tools/armctl-report), the closed-loop test's bound ---
    rms = mx = None
    min_rms = None
    bound_note = "given"
    if a.model_bound and plant == "armsim":
        # exactly tests/loop/test_closed_loop.sh's bound, computed on this run's log
        robot_dir = os.path.dirname(a.config)
        urdf = os.path.join(robot_dir, os.path.basename(robot_dir) + ".urdf")
        script = os.path.join(root, "tests", "loop", "closed_loop_bound.py")
        env = dict(os.environ, PYTHONPATH=os.path.join(root, "build", "gen", "python"))
        r = subprocess.run([os.path.join(root, ".venv", "bin", "python"), script, lcmlog, a.config, urdf],
                           capture_output=True, text=True, env=env)
        m_r = re.search(r"predicted_rms_rad=(\S+)", r.stdout)
        m_m = re.search(r"predicted_max_rad=(\S+)", r.stdout)
        if r.returncode != 0 or not m_r or not m_m:
            fail("tracking", f"tests/loop/closed_loop_bound.py failed (exit {r.returncode}): {(r.stdout + r.stderr).strip()[-300:]}")
        else:
            prms, pmax = float(m_r.group(1)), float(m_m.group(1))
            a.max_rms, a.max_err, min_rms = 1.5 * prms, 1.5 * pmax, 0.5 * prms
            bound_note = f"model {prms:.3g} rad rms, {pmax:.3g} rad max (tests/loop/closed_loop_bound.py)"
            print(f"hil: tracking bound: {min_rms:.3g} <= rms <= {a.max_rms:.3g} rad, max <= {a.max_err:.3g} rad;"
                  f" {bound_note}")
    if plant == "armsim":
        report = os.path.join(root, "build", "bin", "armctl-report")
        if not os.path.exists(report):
            fail("tracking", "build/bin/armctl-report missing (make all)")
        else:
            cmd = [report, lcmlog, "--prefix", "hil-report", "--json"]
            if a.max_rms is not None:
                cmd += ["--max-rms", repr(a.max_rms)]
            if a.max_err is not None:
                cmd += ["--max-err", repr(a.max_err)]
            r = subprocess.run(cmd, capture_output=True, text=True)
            with open(os.path.join(out, "armctl-report.txt"), "w") as f:
                f.write(r.stdout + r.stderr)
            rep = None
            for line in r.stdout.splitlines():
                if line.startswith("{"):
                    rep = json.loads(line)
            if rep is None:
                fail("tracking", f"tools/armctl-report printed no result (exit {r.returncode}): {r.stderr.strip()[-300:]}")
            else:
                rms, mx = rep["rms_err_rad"], rep["max_err_rad"]
                if rep.get("alignment") != "lockstep":
                    fail("tracking", f"armctl-report aligned truth by {rep.get('alignment')}, not lockstep")
                if r.returncode != 0:
                    why = "; ".join(ln.split("FAIL: ", 1)[-1] for ln in r.stderr.splitlines() if "FAIL" in ln)
                    fail("tracking", f"tools/armctl-report: {why or r.stderr.strip()[-300:]}")
    else:
        # real drives: measured position against the trajectory, same bound
        rms, mx = track_errors(state, None)
        if rms is None:
            fail("tracking", "no enabled ARMCTL_STATE samples")
        else:
            if a.max_rms is not None and rms > a.max_rms:
                fail("tracking", f"rms error {rms:.3g} rad > bound {a.max_rms:.3g} rad")
            if a.max_err is not None and mx > a.max_err:
                fail("tracking", f"max error {mx:.3g} rad > bound {a.max_err:.3g} rad")
    if min_rms is not None and rms is not None and rms < min_rms:
        fail("tracking", f"rms error {rms:.3g} rad is below half the model's: the loop is not the one modelled")
    if a.max_rms is None and "tracking" not in fails:
        fail("tracking", "no tracking bound: set HIL_MAX_RMS (and HIL_MAX_ERR); without a plant there is no model bound")

    # --- candump: decode with the project's decoder -----------------------------------------
    r = subprocess.run([dec_bin, "--config", a.config, os.path.join(out, "candump.log")],
                       capture_output=True, text=True)
    if r.returncode != 0:
        fail("decode", f"armctl-candecode failed: {r.stderr.strip()[:300]}")
    rows = [ln.split("\t") for ln in r.stdout.splitlines()]
    # IDs as the decoder prints them (candump's spelling: 29-bit ones with 8 digits)
    ids_seen = Counter(row[2] for row in rows)
    n_frames = len(rows)
    configured = {idstr(jt["cmd"]) for jt in joints} | {idstr(jt["reply"]) for jt in joints}
    foreign_ids = set(info.get("foreign_ids", "").split()) if info.get("inject", "1") != "0" else set()
    if info.get("foreign_eff_id") and foreign_ids:
        foreign_ids.add(info["foreign_eff_id"])
    extra = set(ids_seen) - configured - foreign_ids
    missing = configured - set(ids_seen)
    if extra and iface.startswith("vcan"):
        fail("ids", f"frames on unexpected IDs {sorted(extra)}")
    if missing:
        fail("ids", f"no frames on configured IDs {sorted(missing)}")
    bad = [row for row in rows if row[0] == "bad"]
    if bad:
        fail("decode", f"{len(bad)} frames on configured IDs do not decode, first: {' '.join(bad[0])}")

    # --- frames per tick ---------------------------------------------------------------------
    drive_rows = [row for row in rows if row[0] in ("cmd", "reply")]
    cmds = defaultdict(list)      # joint -> [(t, p, v, kp, kd, tff)]
    replies = Counter()
    for row in drive_rows:
        if row[0] == "cmd":
            cmds[int(row[3])].append(tuple(float(x) for x in (row[1], *row[4:9])))
        else:
            replies[int(row[3])] += 1
    specials = Counter((row[4], int(row[3])) for row in rows if row[0] == "special")
    for jt in joints:
        j = jt["j"]
        nc, nr = len(cmds[j]), replies[j]
        # one command per tick, and one zero-torque command from the shutdown
        if nc != a.ticks + 1:
            fail("frames", f"joint {jt['name']}: {nc} command frames for {a.ticks} ticks (want ticks + 1 for the shutdown)")
        elif abs(cmds[j][-1][5]) > jt["quantum"]:
            fail("frames", f"joint {jt['name']}: the shutdown command has t_ff={cmds[j][-1][5]:.4g} Nm, not 0")
        if specials[("enter", j)] < 1 or specials[("exit", j)] != 1:
            fail("frames", f"joint {jt['name']}: {specials[('enter', j)]} ENTER and {specials[('exit', j)]} EXIT frames")
        # a lockstep plant answers every frame it is sent
        want_r = nc + specials[("enter", j)] + specials[("exit", j)] + specials[("zero", j)]
        if plant == "armsim" and nr != want_r:
            fail("frames", f"joint {jt['name']}: {nr} replies for {want_r} frames sent to the drive")
    # Per tick: in lockstep every joint has at most one frame in flight (sent, not yet
    # answered). Scanning the log, outstanding_j = frames sent to joint j - replies from it must
    # stay in {0, 1}. On an SMP kernel vcan echoes each frame through the sending CPU's backlog,
    # so neighbours from different CPUs can swap in candump's view: a transient -1 or 2 counts
    # as reordered (tolerated natively, never in the single-CPU VM).
    # (until the shutdown: it sends zero torque and EXIT back to back, without waiting)
    outstanding = Counter()
    odd = Counter()
    n_cmd = Counter()
    for row in rows:
        if row[0] == "cmd":
            n_cmd[int(row[3])] += 1
            if n_cmd[int(row[3])] > a.ticks:
                break
        if row[0] in ("cmd", "special"):
            outstanding[int(row[3])] += 1
        elif row[0] == "reply":
            outstanding[int(row[3])] -= 1
        else:
            continue
        for j in range(nj):
            o = outstanding[j]
            if o not in (0, 1):
                odd["reordered" if o in (-1, 2) else "broken"] += 1
    cpus = int(info.get("cpus", "1") or 1)
    if odd["broken"] or (odd["reordered"] and (cpus == 1 or odd["reordered"] > 0.01 * a.ticks)):
        fail("frames", f"lockstep broken: {odd['broken']} points with >1 frame in flight or replies"
                       f" ahead of commands, {odd['reordered']} reordered neighbours ({cpus} CPUs)")
    elif odd["reordered"]:
        print(f"hil: note: {odd['reordered']} neighbouring frames swapped in candump's view ({cpus} CPUs)")

    # --- decode: commands on the wire == ARMCTL_STATE's tau_cmd_Nm ----------------------------
    if state and dec == 1:
        for jt in joints:
            c = cmds[jt["j"]]
            tol = jt["quantum"] * 1.01
            worst, first_bad = 0.0, None
            for i, s_ in enumerate(state):     # command frame k was sent in tick k
                if s_.tick >= len(c):
                    fail("decode", f"joint {jt['name']}: no command frame for tick {s_.tick}")
                    break
                _, _, _, kp, kd, tff = c[s_.tick]
                tau = s_.tau_cmd_Nm[jt["j"]]
                # the wire field clamps to +-t_max
                e = abs(tff - max(-jt["tmax"], min(jt["tmax"], tau)))
                if e > worst:
                    worst = e
                if (e > tol or kp != 0.0 or kd != 0.0) and first_bad is None:
                    first_bad = (s_.tick, tff, tau, kp, kd)
            if first_bad:
                i, tff, tau, kp, kd = first_bad
                fail("decode", f"joint {jt['name']} tick {i}: wire t_ff={tff:.6g} kp={kp:g} kd={kd:g},"
                               f" LCM tau_cmd_Nm={tau:.6g} (quantum {jt['quantum']:.3g} Nm)")
    elif dec != 1:
        fail("decode", f"state decimation {dec}: the HIL config must publish every tick to compare commands")

    # --- foreign frames: on the bus, never in the controller -----------------------------
    foreign_rows = [row for row in rows if row[0] == "foreign"]
    n_foreign = len(foreign_rows)
    injected = int(info.get("injected", "0"))
    inject = info.get("inject", "1") != "0"
    if not inject:
        print("hil: note: HIL_INJECT=0, the foreign-frame check did not run")
        if n_foreign:
            print(f"hil: note: {n_foreign} frames on unconfigured IDs from other devices on {iface}")
    elif injected == 0:
        fail("foreign", "no foreign frames were injected (the loop was not running when they were due)")
    elif n_foreign != injected:
        fail("foreign", f"{injected} foreign frames sent, {n_foreign} on the bus")
    if inject and info.get("inject_done_while_running") != "1":
        fail("foreign", "the injection did not finish while the controller ran")
    if inject and cmds[0] and foreign_rows:
        t_first, t_last = cmds[0][0][0], cmds[0][-1][0]
        outside = [row for row in foreign_rows if not t_first <= float(row[1]) <= t_last]
        if outside:
            fail("foreign", f"{len(outside)} foreign frames outside the loop's run")
    n_replies = sum(replies.values()) + sum(1 for row in rows if row[0] == "bad" and "reply" in row[4])
    n_sent = sum(len(v) for v in cmds.values()) + sum(specials.values())
    if final:
        # the controller's socket got exactly the replies: the kernel filter kept every
        # injected frame away (none reached its user-space filter or decoder)
        if final.get("frames_filtered") != "0" or final.get("frames_malformed") != "0":
            fail("foreign", f"frames reached the controller that its kernel filter should have dropped:"
                            f" frames_filtered={final.get('frames_filtered')} frames_malformed={final.get('frames_malformed')}")
        if final.get("frames_rx") != str(n_replies):
            fail("foreign", f"armctl frames_rx={final.get('frames_rx')}, but {n_replies} reply frames on the bus")
        if final.get("frames_tx") != str(n_sent):
            fail("frames", f"armctl frames_tx={final.get('frames_tx')}, but {n_sent} of its frames on the bus")
    # the kernel's own list of receive filters (taken while armctl ran): an exact 11-bit
    # filter (mask = EFF | RTR | SFF bits) on every reply ID
    rcv = os.path.join(out, "rcvlist.txt")
    if os.path.exists(rcv):
        listed = set()
        with open(rcv) as f:
            for line in f:
                p_ = line.split()
                if len(p_) >= 3 and p_[0] == iface and p_[2].lower() == "c00007ff":
                    listed.add(p_[1].lower().lstrip("0") or "0")
        want_f = {idstr(jt["reply"]) for jt in joints}
        if not want_f <= listed:
            fail("foreign", f"the kernel lists no exact filter for reply IDs {sorted(want_f - listed)} (rcvlist.txt)")
    elif iface.startswith("vcan"):
        fail("foreign", "no snapshot of the kernel's CAN receive filters (rcvlist.txt)")
    if stats and stats[-1].kernel_drops != 0:
        fail("foreign", f"kernel_drops={stats[-1].kernel_drops} (socket receive queue overflowed)")
    foreign_dropped = n_foreign if (inject and n_foreign and "foreign" not in fails) else 0

    # --- LCM channels at their rates ----------------------------------------------------------
    channels = CHANNELS if plant == "armsim" else [c for c in CHANNELS if c != "ARMSIM_TRUTH"]
    present = [ch for ch in channels if msgs.get(ch)]
    for ch in channels:
        if not msgs.get(ch):
            fail("lcm", f"no messages on {ch}")
    if state and truth:
        if abs(len(truth) - len(state) * dec) > 2 * dec and len(truth) < len(state):
            fail("lcm", f"ARMSIM_TRUTH has {len(truth)} messages for {len(state)} ARMCTL_STATE")
    if len(state) >= 2:
        wall_s = (state[-1].t_mono_ns - state[0].t_mono_ns) * 1e-9
        period_s = None
        if len(stats) >= 2:
            d = sorted((b.t_mono_ns - a_.t_mono_ns) * 1e-9 for a_, b in zip(stats, stats[1:]))
            period_s = d[len(d) // 2]
            want_n = wall_s / period_s
            if abs(len(stats) - want_n) > max(2.0, 0.1 * want_n):
                fail("lcm", f"ARMCTL_STATS: {len(stats)} messages over {wall_s:.1f} s wall, expected ~{want_n:.0f}")
        status = msgs.get("ARMCTL_STATUS", [])
        if wall_s > 0.5 and len(status) < 0.5 * 10 * wall_s:
            fail("lcm", f"ARMCTL_STATUS: {len(status)} messages over {wall_s:.1f} s wall, expected >= 10 Hz")
    lcm_channels = len(present)

    summary = (f"kernel={kernel} bus=socketcan:{iface} ticks={n_ticks} "
               f"rms_err_rad={fmt(rms)} max_err_rad={fmt(mx)} frames={n_frames} "
               f"foreign_frames_dropped={foreign_dropped} lcm_channels={lcm_channels}")
    with open(os.path.join(out, "summary.txt"), "w") as f:
        f.write(summary + "\n")
    if fails:
        print(f"hil: FAILED {summary} failed={','.join(dict.fromkeys(fails))}")
        return 1
    print(f"hil: {summary}")
    return 0


def idstr(i):
    return f"{i:x}" if i <= 0x7FF else f"{i:08x}"


def fmt(x):
    return "nan" if x is None else f"{x:.3g}"


def track_errors(state, _truth=None):
    """rms and max over joints and enabled ticks of |q_measured - q_des| (real drives, no truth)."""
    sq, n, mx = 0.0, 0, 0.0
    for s in state:
        if getattr(s, "ctl_state", STATE_ENABLED) != STATE_ENABLED:
            continue
        for j in range(s.n):
            e = s.q_rad[j] - s.q_des_rad[j]
            sq += e * e
            n += 1
            mx = max(mx, abs(e))
    if n == 0:
        return None, None
    return math.sqrt(sq / n), mx


if __name__ == "__main__":
    sys.exit(main())
