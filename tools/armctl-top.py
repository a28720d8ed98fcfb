"""armctl-top: a live view of a running armctl from its LCM telemetry.

On a terminal it redraws one screen (joints, loop statistics, status, recent events) every
--period seconds; otherwise (a pipe, a log, CI) it prints plain lines at that period.
  armctl-top [--lcm URL] [--period S] [--duration S] [--plain]
"""
import argparse
import math
import os
import select
import signal
import sys
import time

import lcm

from armctl import event_t, joint_state_t, loop_stats_t, sim_truth_t, status_t

DEFAULT_URL = os.environ.get("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0")


def url_is_local(url):
    """firmware/config.c lcm_url_is_local: memq://, file://, or udpm:// with ttl=0 exactly."""
    if url.startswith(("memq://", "file://")):
        return True
    if not url.startswith("udpm://") or "?" not in url:
        return False
    params = dict(p.split("=", 1) for p in url.split("?", 1)[1].split("&") if "=" in p)
    return params.get("ttl") == "0"


class View:
    def __init__(self):
        self.state = None
        self.stats = None
        self.status = None
        self.truth = None
        self.events = []
        self.n_state = 0
        self.err_sq = 0.0
        self.err_n = 0
        self.err_max = 0.0

    def on_state(self, ch, data):
        self.state = joint_state_t.decode(data)
        # lcm-gen's Python decodes boolean arrays as one-shot map objects
        self.state.saturated = list(self.state.saturated)
        self.state.feedback_fresh = list(self.state.feedback_fresh)
        self.n_state += 1
        if self.state.ctl_state == 2:
            for j in range(self.state.n):
                e = self.state.q_des_rad[j] - self.state.q_rad[j]
                self.err_sq += e * e
                self.err_n += 1
                self.err_max = max(self.err_max, abs(e))

    def on_stats(self, ch, data):
        self.stats = loop_stats_t.decode(data)

    def on_status(self, ch, data):
        self.status = status_t.decode(data)

    def on_truth(self, ch, data):
        self.truth = sim_truth_t.decode(data)

    def on_event(self, ch, data):
        e = event_t.decode(data)
        self.events.append(e)
        self.events = self.events[-6:]

    def rms(self):
        return math.sqrt(self.err_sq / self.err_n) if self.err_n else float("nan")

    def line(self):
        st, ss, s = self.state, self.stats, self.status
        head = f"armctl-top: state={s.state_name if s else '?'} robot={s.robot if s else '?'} law={s.law if s else '?'}"
        if st:
            head += f" t={st.t_s:.3f}s tick={st.tick}"
            head += " q=[" + ",".join(f"{x:+.3f}" for x in st.q_rad) + "]"
            head += " e=[" + ",".join(f"{d - q:+.4f}" for d, q in zip(st.q_des_rad, st.q_rad)) + "]"
            head += " tau=[" + ",".join(f"{x:+.2f}" for x in st.tau_cmd_Nm) + "]"
        if ss:
            head += (f" lat_mean_us={ss.wake_latency_mean_us:.1f} lat_max_us={ss.wake_latency_max_us:.1f}"
                     f" compute_mean_us={ss.compute_mean_us:.1f} overruns={ss.overruns} missed_feedback={ss.missed_feedback}")
        head += f" rms_err_rad={self.rms():.5f}"
        return head

    def screen(self):
        st, ss, s = self.state, self.stats, self.status
        out = ["\x1b[H\x1b[2J"]
        out.append(f"armctl-top   robot {s.robot if s else '?'}   law {s.law if s else '?'}   estimator "
                   f"{s.estimator if s else '?'}   bus {s.bus if s else '?'}")
        out.append(f"state {s.state_name.upper() if s else '?'}   last event: {s.last_event if s else ''}")
        out.append("")
        if st:
            out.append(f"t = {st.t_s:9.3f} s   tick {st.tick}   trajectory t = {st.traj_t_s:8.3f} s")
            out.append(f"{'joint':<12}{'q [rad]':>10}{'q_des':>10}{'err':>10}{'qd_est':>10}{'qd_des':>10}"
                       f"{'tau_cmd':>10}{'tau_meas':>10}  sat fresh")
            for j in range(st.n):
                out.append(f"{st.name[j]:<12}{st.q_rad[j]:10.4f}{st.q_des_rad[j]:10.4f}"
                           f"{st.q_des_rad[j] - st.q_rad[j]:10.5f}{st.qd_est_rad_s[j]:10.3f}"
                           f"{st.qd_des_rad_s[j]:10.3f}{st.tau_cmd_Nm[j]:10.3f}{st.tau_meas_Nm[j]:10.3f}"
                           f"  {'*' if st.saturated[j] else ' '}   {'y' if st.feedback_fresh[j] else 'N'}")
            out.append(f"tracking (controller's view, enabled ticks): rms {self.rms():.5f} rad  max {self.err_max:.5f} rad")
        else:
            out.append("waiting for ARMCTL_STATE ...")
        out.append("")
        if ss:
            out.append(f"loop [{ss.clock}] period {ss.period_mean_us:8.1f} us (max {ss.period_max_us:.1f})   "
                       f"wake latency {ss.wake_latency_mean_us:6.1f} us (max {ss.wake_latency_max_us:.1f})   "
                       f"compute {ss.compute_mean_us:6.1f} us (max {ss.compute_max_us:.1f})")
            out.append(f"overruns {ss.overruns}   missed feedback {ss.missed_feedback}   frames rx {ss.frames_rx} "
                       f"tx {ss.frames_tx} filtered {ss.frames_filtered} malformed {ss.frames_malformed}   "
                       f"telemetry dropped {ss.telemetry_dropped}")
            hist = list(ss.latency_hist)
            top = max(hist) if hist and max(hist) > 0 else 1
            bars = "".join(" .:-=+*#%@"[min(9, int(9 * h / top + 0.999))] if h else " " for h in hist[:40])
            out.append(f"latency histogram (0..{40 * ss.bin_us:.0f} us, {ss.bin_us:.0f} us bins): |{bars}|")
        if self.truth:
            out.append("plant truth  q = [" + ", ".join(f"{x:.4f}" for x in self.truth.q_rad) + f"]   step {self.truth.step}")
        out.append("")
        out.append("events:")
        for e in self.events:
            out.append(f"  [{['info', 'warn', 'ERROR'][max(0, min(2, e.severity))]}] tick {e.tick}: {e.text}")
        return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lcm", default=DEFAULT_URL)
    ap.add_argument("--period", type=float, default=0.5)
    ap.add_argument("--duration", type=float, default=0.0, help="stop after S seconds (0: until Ctrl-C)")
    ap.add_argument("--plain", action="store_true", help="plain lines even on a terminal")
    a = ap.parse_args()
    if not url_is_local(a.lcm):
        print(f"armctl-top: LCM '{a.lcm}' must keep ttl=0 so traffic stays on this host", file=sys.stderr)
        return 2
    lc = lcm.LCM(a.lcm)
    v = View()
    lc.subscribe("ARMCTL_STATE", v.on_state)
    lc.subscribe("ARMCTL_STATS", v.on_stats)
    lc.subscribe("ARMCTL_STATUS", v.on_status)
    lc.subscribe("ARMCTL_EVENT", v.on_event)
    lc.subscribe("ARMSIM_TRUTH", v.on_truth)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    tty = sys.stdout.isatty() and not a.plain
    t0 = time.monotonic()
    next_draw = t0
    fd = lc.fileno()
    while not stop:
        now = time.monotonic()
        if a.duration and now - t0 >= a.duration:
            break
        r, _, _ = select.select([fd], [], [], max(0.0, min(0.05, next_draw - now)))
        if r:
            lc.handle()
        if time.monotonic() >= next_draw:
            next_draw += a.period
            sys.stdout.write(v.screen() if tty else v.line() + "\n")
            sys.stdout.flush()
    if not tty:
        print(v.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())
