#!/usr/bin/env python3
"""tools/model/modelcheck.py reproduces Tang & Tourassis's figures for the JPL/Stanford
positioning system at eps = 0.25 and its safe simplifier keeps D^ positive definite."""
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.dont_write_bytecode = True   # no __pycache__ in the source tree
sys.path.insert(0, os.path.join(ROOT, "tools", "model"))
import modelcheck as mc  # noqa: E402

fails = []


def check(name, got, want, tol):
    ok = abs(got - want) <= tol
    print("%-44s %12.2f  want %12.2f +- %g  %s" % (name, got, want, tol, "ok" if ok else "FAIL"))
    if not ok:
        fails.append(name)


m = mc.JPL
g0 = np.linspace(0, 2 * math.pi, 720, endpoint=False)
g1 = np.linspace(0, 44, 441)
Q0, Q1 = np.meshgrid(g0, g1, indexing="ij")
terms = mc.evaluate_terms(m, (Q0, Q1))
D = mc.assemble(terms, 3)
dropped, kmax = mc.tang_simplify(terms, 0.25)
# only d11's constant 196 is dropped (the paper: "only d11 is affected")
check("terms dropped at eps = 0.25", sum(len(v) for v in dropped.values()), 1, 0)
check("d11 dropped term k", terms[(0, 0)][list(dropped[(0, 0)])[0]][0], 196.0, 0)
Dh = mc.assemble(terms, 3, dropped)
check("error bound k_max eps [oz in^2]", kmax[(0, 0)] * 0.25, 218.79, 0.005)
check("average d11 error [oz in^2]", np.abs(D[..., 0, 0] - Dh[..., 0, 0]).mean(), 196.0, 1e-9)
check("range of d11 [oz in^2]", D[..., 0, 0].max() - D[..., 0, 0].min(), 356.0, 1e-6)
derr = np.abs(np.linalg.det(D) - np.linalg.det(Dh))
check("average det error (paper 42 521)", derr.mean(), 42521.0, 60.0)
check("det error at q3 = 44 in (paper's maximum 48 323)", derr[:, -1].max(), 48323.0, 1.0)
check("maximum det error (at q3 = 0)", derr.max(), 196 * 0.45 * 668, 1.0)
pd_h = mc.is_pd(Dh)
n, _ = mc.pieces(pd_h, True)
check("disjoint pieces of the usable workspace", n, 2, 0)
check("D (full model) positive definite everywhere", float(mc.is_pd(D).all()), 1.0, 0)
safe = mc.safe_simplify(terms, 3, D, 0.25, 0.5)
check("safe simplifier drops at eps = 0.25", sum(len(v) for v in safe.values()), 0, 0)
safe = mc.safe_simplify(terms, 3, D, 1.0, 0.5)
Ds = mc.assemble(terms, 3, safe)
lam = mc.gen_eig(Ds, D)
check("safe simplifier at eps = 1: 0.5 D <= D^ <= 1.5 D", float(lam[..., 0].min() >= 0.5 and lam[..., -1].max() <= 1.5), 1.0, 0)
check("safe simplifier at eps = 1 still drops something", float(sum(len(v) for v in safe.values()) > 0), 1.0, 0)
# the URDF path: our Stanford model's positioning block, expanded on the trigonometric basis
tool = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build/bin/armctl-model")
if os.path.exists(tool):
    sm = mc.expand_urdf(os.path.join(ROOT, "robots/stanford/stanford.urdf"), [0, 1, 2], [1, 2], tool, {}, samples=80)
    d33 = sm["entries"]["3,3"]
    check("Stanford d33 = m3 + m4 + m5 + m6 [kg]", d33[0][0] if len(d33) == 1 else -1, 6.47, 1e-9)
    d22 = {e: k for k, e in sm["entries"]["2,2"]}
    check("Stanford d22 (q3/q3max)^2 coefficient = 6.47 q3max^2", d22["(q3/2.7432)**2"], 6.47 * 2.7432 ** 2, 1e-6)
else:
    print("armctl-model not built (%s): URDF expansion not checked" % tool)
print("test_modelcheck: %s" % ("FAILED: " + ", ".join(fails) if fails else "all figures reproduced"))
sys.exit(1 if fails else 0)
