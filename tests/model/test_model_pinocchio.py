#!/usr/bin/env python3
"""Our model agrees with Pinocchio's to 1e-9 relative on every shipped robot.

Runs armctl-model (path in argv[1]) for random states of each robot under robots/ and compares
M, G, C qd, N and the RNEA torque with Pinocchio (PyPI `pin`, Python bindings) on the same
URDF. make deps installs pinocchio (PyPI pin) into .venv, so a missing pinocchio is a failure,
never a skip; exits 1 on disagreement."""
import json
import math
import os
import random
import subprocess
import sys

try:
    import numpy as np
    import pinocchio as pin
except ImportError as e:  # pragma: no cover
    print("test_model_pinocchio: FAIL: pinocchio is not importable (%s); run make deps" % e)
    sys.exit(1)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build/bin/armctl-model")
ROBOTS = ["two_link_planar", "two_link_polar", "three_link_cylindrical", "scara", "stanford",
          "puma560", "lai_two_link_vertical", "seven_dof_arm"]
STATES = 25
TOL = 1e-9


def ours(urdf, q, qd, qdd):
    out = subprocess.run([TOOL, urdf, "--frictionless", "--q", ",".join("%.17g" % x for x in q),
                          "--qd", ",".join("%.17g" % x for x in qd), "--qdd", ",".join("%.17g" % x for x in qdd)],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def main():
    rng = random.Random(4)
    worst_all = 0.0
    failed = []
    for name in ROBOTS + ["tests/model/tree_arm.urdf"]:
        urdf = os.path.join(ROOT, name) if name.endswith(".urdf") else os.path.join(ROOT, "robots", name, name + ".urdf")
        model = pin.buildModelFromUrdf(urdf)
        model.gravity.linear = np.array([0, 0, -9.81])
        data = model.createData()
        # our joint order (depth first) by name -> pinocchio's velocity index
        names = ours(urdf, [0.0] * model.nv, [0.0] * model.nv, [0.0] * model.nv)["joints"]
        jid = [model.getJointId(n) for n in names]
        vidx = [model.joints[j].idx_v for j in jid]
        worst = {"M": 0.0, "G": 0.0, "Cqd": 0.0, "N": 0.0, "tau": 0.0}
        for _ in range(STATES):
            q, qd, qdd = [], [], []
            for j in jid:
                lo, hi = model.lowerPositionLimit[model.joints[j].idx_q], model.upperPositionLimit[model.joints[j].idx_q]
                if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo or hi - lo > 1e3:
                    lo, hi = -math.pi, math.pi
                q.append(rng.uniform(lo, hi))
                qd.append(rng.uniform(-2, 2))
                qdd.append(rng.uniform(-2, 2))
            d = ours(urdf, q, qd, qdd)
            qp = pin.neutral(model)
            vp = np.zeros(model.nv)
            ap = np.zeros(model.nv)
            for k, j in enumerate(jid):
                jm = model.joints[j]
                if jm.nq == 2:  # continuous joint: (cos, sin)
                    qp[jm.idx_q:jm.idx_q + 2] = [math.cos(q[k]), math.sin(q[k])]
                else:
                    qp[jm.idx_q] = q[k]
                vp[jm.idx_v] = qd[k]
                ap[jm.idx_v] = qdd[k]
            P = np.array(vidx)
            M = pin.crba(model, data, qp)
            M = np.triu(M) + np.triu(M, 1).T
            ref = {
                "M": M[np.ix_(P, P)],
                "G": pin.computeGeneralizedGravity(model, data, qp)[P],
                "N": pin.nonLinearEffects(model, data, qp, vp)[P],
                "tau": pin.rnea(model, data, qp, vp, ap)[P],
                "Cqd": (pin.computeCoriolisMatrix(model, data, qp, vp) @ vp)[P],
            }
            for key, r in ref.items():
                o = np.array(d[key])
                rel = np.abs(o - r).max() / max(1.0, np.abs(r).max())
                worst[key] = max(worst[key], rel)
        w = max(worst.values())
        worst_all = max(worst_all, w)
        print("%-24s n=%d  max relative difference: %s" % (name, model.nv,
              "  ".join("%s %.1e" % (k, v) for k, v in worst.items())))
        if w > TOL:
            failed.append(name)
    print("worst over all robots: %.2e (tolerance %.0e)" % (worst_all, TOL))
    if failed:
        print("FAILED: disagree with Pinocchio beyond %g: %s" % (TOL, ", ".join(failed)))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
