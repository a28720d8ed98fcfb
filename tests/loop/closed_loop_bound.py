"""The tracking-error bound of the closed-loop test, from the gains.

Per joint j, with e = q_d - q, the PID law tau_j = kp e + kd e' + ki Int(e) on the plant
M(q) q'' + V + G + F = tau gives, linearised about the desired trajectory,

    M_jj(q_d) e'' + kd e' + kp e + ki Int(e) = tau_id_j(t),

where tau_id = M(q_d) q_d'' + V(q_d, q_d') + G(q_d) + F(q_d') is the inverse-dynamics torque along
the trajectory (Lewis-Dawson-Abdallah Example 3.2-2 closed form, the URDF's masses, lengths,
damping and friction). This script integrates that linear error model with the gains of the
config over the trajectory the controller logged (ARMCTL_STATE q_des, qd_des, qdd_des) and prints
the predicted RMS and maximum error. The model leaves out the velocity-estimator lag, the one-tick
transport delay, encoder quantisation and the error coupling between joints. On the demo robot
the prediction and the Bullet plant agree to about 1 % (RMS 2.58e-3 rad predicted, 2.59e-3
measured); the test allows 1.5x the prediction, and fails below 0.5x too, so a loop that does not
really close on the plant (a plant without gravity, a controller reading the truth) fails.

  closed_loop_bound.py LOG CONFIG_YAML URDF  ->  "predicted_rms_rad=<x> predicted_max_rad=<y>"
"""
import math
import sys
import xml.etree.ElementTree as ET

import lcm
import numpy as np

from armctl import joint_state_t


def urdf_params(path):
    root = ET.parse(path).getroot()
    links = {l.get("name"): l for l in root.findall("link")}
    joints = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    m, a, b, f = [], [], [], []
    for j in joints:
        child = links[j.find("child").get("link")]
        m.append(float(child.find("inertial/mass").get("value")))
        a.append(float(child.find("inertial/origin").get("xyz").split()[0]))  # point mass at the link end
        dyn = j.find("dynamics")
        b.append(float(dyn.get("damping", 0)) if dyn is not None else 0.0)
        f.append(float(dyn.get("friction", 0)) if dyn is not None else 0.0)
    return m, a, b, f


def gains(path):
    """kp, ki, kd per joint from the YAML (a tiny reader: the flow-style pid lines)."""
    out = []
    for line in open(path):
        line = line.strip()
        if line.startswith("pid:"):
            body = line[line.index("{") + 1:line.rindex("}")]
            kv = {k.strip(): v for k, v in (x.split(":") for x in body.split(","))}
            out.append(tuple(float(kv[k].strip()) for k in ("kp", "ki", "kd")))
    return out


def main():
    log, cfg, urdf = sys.argv[1:4]
    (m1, m2), (a1, a2), damp, fric = urdf_params(urdf)
    g = 9.8
    K = gains(cfg)
    ticks = []
    for ev in lcm.EventLog(log, "r"):
        if ev.channel == "ARMCTL_STATE":
            s = joint_state_t.decode(ev.data)
            if s.ctl_state == 2:
                ticks.append((s.tick, s.q_des_rad, s.qd_des_rad_s, s.qdd_des_rad_s2))
    ticks.sort()
    dt = 0.001
    e = np.zeros(2)
    ed = np.zeros(2)
    integ = np.zeros(2)
    errs = []
    for _, q, qd, qdd in ticks:
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        M = np.array([[(m1 + m2) * a1 ** 2 + m2 * a2 ** 2 + 2 * m2 * a1 * a2 * c2, m2 * a2 ** 2 + m2 * a1 * a2 * c2],
                      [m2 * a2 ** 2 + m2 * a1 * a2 * c2, m2 * a2 ** 2]])                       # (16)
        V = np.array([-m2 * a1 * a2 * (2 * qd[0] * qd[1] + qd[1] ** 2) * s2, m2 * a1 * a2 * qd[0] ** 2 * s2])
        G = np.array([(m1 + m2) * g * a1 * math.cos(q[0]) + m2 * g * a2 * math.cos(q[0] + q[1]),
                      m2 * g * a2 * math.cos(q[0] + q[1])])                                     # (15)
        F = np.array([damp[j] * qd[j] + fric[j] * math.copysign(1.0, qd[j]) * min(1.0, abs(qd[j]) / 0.01) for j in range(2)])
        tau_id = M @ np.array(qdd) + V + G + F
        for j in range(2):
            kp, ki, kd = K[j]
            edd = (tau_id[j] - kp * e[j] - kd * ed[j] - integ[j]) / M[j, j]
            ed[j] += dt * edd
            e[j] += dt * ed[j]
            integ[j] += dt * ki * e[j]
        errs.append(e.copy())
    errs = np.array(errs[1:])
    if errs.size == 0:
        print("closed_loop_bound: no enabled ticks in the log", file=sys.stderr)
        return 1
    # the controller starts with the integrator empty while gravity is already there: the first
    # ticks carry the same transient in the model as in the plant
    print(f"predicted_rms_rad={math.sqrt(np.mean(errs ** 2)):.6f} predicted_max_rad={np.max(np.abs(errs)):.6f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
