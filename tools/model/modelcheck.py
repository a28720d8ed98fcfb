#!/usr/bin/env python3
"""modelcheck: the Tang & Tourassis study ("Mathematical deficiencies of numerically simplified
dynamic robot models", IEEE TAC 1989) as a tool.

  modelcheck.py [--eps 0.25] [--png out.png] [--margin 0.5] [--grid 720x441] [--model FILE.json]
  modelcheck.py --urdf robots/stanford/stanford.urdf --dofs 0,1,2 --axes 1,2 [--tool build/bin/armctl-model]

1. Expands every inertia coefficient d_ij into its terms k_i alpha_i(q) (4), |alpha_i| <= 1;
2. applies their simplification at tolerance eps (steps 1-5: drop the smallest terms while the
   sum of their |p_i| = |k_i| / k_max stays <= eps);
3. over the joint workspace (a grid) reports the error bound k_max eps, the average and maximum
   coefficient error, the range of det D, the average and maximum determinant error, the
   fraction of the workspace where the simplified D^ is not positive definite and how many
   disjoint pieces the usable (D^ > 0) workspace falls into, beside the paper's figures;
4. writes a PNG of det D and det D^ over (q2, q3) like their Figs. 1-3 (--png);
5. then does what the paper asks for ("simplification procedures that preserve the inherent
   properties"): drops terms in the same order, but only while D^(q) >= (1 - margin) D(q) over
   the whole workspace (generalised eigenvalues of (D^, D) at least 1 - margin: the simplified
   kinetic energy is never below 1 - margin of the true one, so D^ stays positive definite with
   a margin that does not depend on units), and reports what it saved.

The built-in model is the JPL/Stanford positioning system of the paper, (7): D(q2, q3) in
oz in^2 (rotations) and oz in / oz, 0 <= q2 <= 360 deg, 0 <= q3 <= 44 in. --model reads another
one from JSON: {"joints": [{"name": "q2", "lo": 0, "hi": 6.283}, ...], "n": 3,
"entries": {"1,1": [[k, "alpha expression in numpy, e.g. sin(q2)**2*(q3/44)"], ...], ...}}.
--urdf expands a shipped robot's inertia matrix itself: the block D of joints --dofs of M(q) from
our model (armctl-model), as a function of the two joints --axes (the others held at 0, or
--fixed), is fitted exactly on the basis {1, cos q, sin q, cos 2q, sin 2q} per revolute and
{1, x, x^2} (x = q / max|q|) per prismatic joint: every basis function has |alpha| <= 1, as (5)
requires, and the fit residual is printed (it is round-off when the basis spans D).
"""
import argparse
import json
import math
import sys

import numpy as np

JPL = {
    "name": "JPL/Stanford positioning system (Tang & Tourassis 1989, (7))",
    "n": 3,
    "joints": [{"name": "q2", "lo": 0.0, "hi": 2 * math.pi, "periodic": True, "unit": "deg", "scale": 180 / math.pi},
               {"name": "q3", "lo": 0.0, "hi": 44.0, "periodic": False, "unit": "in", "scale": 1.0}],
    "entries": {
        "1,1": [[196.0, "1 + 0*q2"], [356.0, "sin(q2)**2"], [755.04, "(q3/44)**2*sin(q2)**2"],
                [-875.16, "(q3/44)*sin(q2)**2"]],
        "1,2": [[64.0, "cos(q2)"], [-108.68, "(q3/44)*cos(q2)"]],
        "2,2": [[668.0, "1 + 0*q2"], [755.04, "(q3/44)**2 + 0*q2"], [-875.16, "(q3/44) + 0*q2"]],
        "1,3": [[-2.47, "sin(q2)"]],
        "3,3": [[0.45, "1 + 0*q2"]],
    },
    "paper": {"bound": 218.79, "coef_avg": 196.0, "coef_range": 356.0, "det_range": 151856.0,
              "det_max_err": 48323.0, "det_avg_err": 42521.0, "not_pd_pct": 1.0, "pieces": 2},
}


def evaluate_terms(model, grid):
    """terms[(i,j)] = list of (k, alpha(q) on the grid)"""
    env = {"sin": np.sin, "cos": np.cos, "sqrt": np.sqrt, "pi": np.pi}
    for jt, g in zip(model["joints"], grid):
        env[jt["name"]] = g
    out = {}
    for key, terms in model["entries"].items():
        i, j = (int(x) - 1 for x in key.split(","))
        out[(i, j)] = [(float(k), np.broadcast_to(eval(expr, {"__builtins__": {}}, env), grid[0].shape))
                       for k, expr in terms]
    return out


def tang_simplify(terms, eps):
    """Steps 1-5: per coefficient, order |k_1| <= ... <= |k_M| = k_max, drop the first L with
    sum |p_i| <= eps. Returns {key: set of dropped term indices}, {key: k_max}."""
    dropped, kmax = {}, {}
    for key, ts in terms.items():
        ks = [abs(k) for k, _ in ts]
        km = max(ks)
        kmax[key] = km
        order = sorted(range(len(ts)), key=lambda t: ks[t])
        s, d = 0.0, set()
        for t in order:
            if s + ks[t] / km <= eps + 1e-12 and len(d) < len(ts) - 1:
                s += ks[t] / km
                d.add(t)
            else:
                break
        dropped[key] = d
    return dropped, kmax


def assemble(terms, n, dropped=None):
    shape = next(iter(terms.values()))[0][1].shape
    D = np.zeros(shape + (n, n))
    for (i, j), ts in terms.items():
        v = sum(k * a for t, (k, a) in enumerate(ts) if not dropped or t not in dropped.get((i, j), ()))
        D[..., i, j] = v
        D[..., j, i] = v
    return D


def is_pd(D):
    """positive definite at each grid point: all leading principal minors > 0 (Sylvester)"""
    n = D.shape[-1]
    ok = np.ones(D.shape[:-2], dtype=bool)
    for k in range(1, n + 1):
        ok &= np.linalg.det(D[..., :k, :k]) > 0
    return ok


def gen_eig(Dh, D):
    """eigenvalues of L^-1 D^ L^-T (D = L L^T) at each grid point, ascending: the ratios of the
    simplified to the true kinetic energy over all velocities (D must be PD)"""
    L = np.linalg.cholesky(D)
    Li = np.linalg.inv(L)
    S = Li @ Dh @ np.swapaxes(Li, -1, -2)
    return np.linalg.eigvalsh(S)


def gen_eig_min(Dh, D):
    return gen_eig(Dh, D)[..., 0]


def pieces(mask, periodic0):
    """connected components (4-neighbour) of mask[i0, i1]; axis 0 wraps if periodic0"""
    lab = -np.ones(mask.shape, dtype=int)
    n0, n1 = mask.shape
    count = 0
    for s0 in range(n0):
        for s1 in range(n1):
            if not mask[s0, s1] or lab[s0, s1] >= 0:
                continue
            stack = [(s0, s1)]
            lab[s0, s1] = count
            while stack:
                a, b = stack.pop()
                for da, db in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    x, y = a + da, b + db
                    if periodic0:
                        x %= n0
                    if 0 <= x < n0 and 0 <= y < n1 and mask[x, y] and lab[x, y] < 0:
                        lab[x, y] = count
                        stack.append((x, y))
            count += 1
    return count, lab


def report(model, eps, grid_n, png, margin):
    j0, j1 = model["joints"]
    periodic = j0.get("periodic", False)
    n0, n1 = grid_n
    # a periodic axis: do not repeat the end point
    g0 = np.linspace(j0["lo"], j0["hi"], n0, endpoint=not periodic)
    g1 = np.linspace(j1["lo"], j1["hi"], n1)
    Q0, Q1 = np.meshgrid(g0, g1, indexing="ij")
    terms = evaluate_terms(model, (Q0, Q1))
    n = model["n"]
    D = assemble(terms, n)
    dropped, kmax = tang_simplify(terms, eps)
    Dh = assemble(terms, n, dropped)
    detD, detDh = np.linalg.det(D), np.linalg.det(Dh)
    pd_true = is_pd(D)
    pd_h = is_pd(Dh)
    usable, _ = pieces(pd_h, periodic)
    # (*) the arm's joints are spherical coordinates (q1 azimuth, q2 polar angle, q3 radius):
    # the Cartesian volume element is q3^2 |sin q2| dq1 dq2 dq3, so a band around sin q2 = 0
    # is a large piece of joint space but a small piece of the workspace volume
    w = np.abs(np.sin(Q0)) * Q1 ** 2 if model is JPL else np.ones_like(Q0)
    vol_frac = float((w * (~pd_h)).sum() / w.sum())
    print("modelcheck: %s, eps = %g, grid %d x %d over %s in [%g, %g] %s, %s in [%g, %g] %s" % (
        model["name"], eps, n0, n1, j0["name"], j0["lo"] * j0.get("scale", 1), j0["hi"] * j0.get("scale", 1),
        j0.get("unit", ""), j1["name"], j1["lo"] * j1.get("scale", 1), j1["hi"] * j1.get("scale", 1), j1.get("unit", "")))
    if not pd_true.all():
        print("  WARNING: the full model itself is not positive definite on %.2f %% of the grid" % (100 * (1 - pd_true.mean())))
    print("  terms (k_i alpha_i) and what the procedure drops:")
    for key in sorted(terms):
        for t, (k, _) in enumerate(terms[key]):
            expr = model["entries"]["%d,%d" % (key[0] + 1, key[1] + 1)][t][1]
            print("    d%d%d  %+10.3f  p = %+.3f  %-28s %s" % (key[0] + 1, key[1] + 1, k, k / kmax[key], expr,
                                                           "dropped" if t in dropped[key] else ""))
    rows = []
    paper = model.get("paper", {})
    for key in sorted(terms):
        if not dropped[key]:
            continue
        err = np.abs(D[..., key[0], key[1]] - Dh[..., key[0], key[1]])
        bound = kmax[key] * eps
        rng = D[..., key[0], key[1]].max() - D[..., key[0], key[1]].min()
        rows.append(("d%d%d error bound k_max eps" % (key[0] + 1, key[1] + 1), bound, paper.get("bound")))
        rows.append(("d%d%d average error" % (key[0] + 1, key[1] + 1), err.mean(), paper.get("coef_avg")))
        rows.append(("d%d%d maximum error" % (key[0] + 1, key[1] + 1), err.max(), None))
        rows.append(("d%d%d range" % (key[0] + 1, key[1] + 1), rng, paper.get("coef_range")))
    derr = np.abs(detD - detDh)
    rows += [("range of det D", detD.max() - detD.min(), paper.get("det_range")),
             ("det D min .. max", None, None),
             ("average determinant error", derr.mean(), paper.get("det_avg_err")),
             ("maximum determinant error", derr.max(), paper.get("det_max_err")),
             ("det error at the q3 = max edge (max)", derr[:, -1].max(), paper.get("det_max_err")),
             ("joint space (q2, q3) where D^ not PD [%]", 100 * (1 - pd_h.mean()), paper.get("not_pd_pct")),
             ("workspace volume where D^ not PD [%] (*)", 100 * vol_frac, paper.get("not_pd_pct")),
             ("disjoint pieces of the usable workspace", usable, paper.get("pieces"))]
    print("  %-42s %14s %14s" % ("", "modelcheck", "paper"))
    for name, v, p in rows:
        if name == "det D min .. max":
            print("  %-42s %14s %14s" % (name, "%.0f .. %.0f" % (detD.min(), detD.max()), ""))
            continue
        print("  %-42s %14.2f %14s" % (name, v, "" if p is None else ("%g" % p)))
    if paper:
        i1 = np.argmax(derr.max(axis=0))
        print("  note: |det D - det D^| = 196 d22(q3) d33 does not depend on q2; it is largest at %s = %.1f %s"
              % (j1["name"], g1[i1] * j1.get("scale", 1), j1.get("unit", "")))
        print("        (d22 = 668 there). The paper's 48 323 is its value at q3 = 44 in (d22 = 547.88), a local")
        print("        maximum only; its average 42 521 = 196 * 0.45 * mean(d22) agrees with ours.")
        print("  (*) volume element q3^2 |sin q2| of the spherical workspace (q3 the radius): the paper's")
        print("      'reduces the usable workspace by approximately 1 percent' is this volume fraction;")
        print("      in joint space the non-PD bands around q2 = 0 and 180 deg cover the larger share.")

    # the property-preserving simplifier
    print("\n  property-preserving simplification (drop a term only if (1 - m) D <= D^ <= (1 + m) D, m = %.2f,"
          " on the whole grid):" % margin)
    for e in sorted(set([eps, 0.5, 0.75, 1.0])):
        keep = safe_simplify(terms, n, D, e, margin)
        tang, _ = tang_simplify(terms, e)
        nt = sum(len(v) for v in tang.values())
        ns = sum(len(v) for v in keep.values())
        Ds = assemble(terms, n, keep)
        lam = gen_eig(Ds, D)
        Dt = assemble(terms, n, tang)
        pdt = is_pd(Dt)
        cerr = max((np.abs(D[..., i, j] - Ds[..., i, j]).max() for (i, j) in terms), default=0.0)
        print("    eps %.2f: Tang drops %d terms (D^ not PD on %5.2f %% of the workspace); safe drops %d "
              "(energy ratio D^/D in [%.3f, %.3f], max coefficient error %.3g, det error max %.3g)%s" % (
                  e, nt, 100 * (1 - pdt.mean()), ns, lam[..., 0].min(), lam[..., -1].max(), cerr,
                  np.abs(np.linalg.det(Ds) - detD).max(),
                  "" if ns == 0 else ": " + ", ".join(
                      "d%d%d %+.4g" % (k[0] + 1, k[1] + 1, terms[k][t][0]) for k in sorted(keep) for t in sorted(keep[k]))))
    total = sum(len(v) for v in terms.values())
    print("    (the full model has %d terms; every dropped term saves its multiplications at run time)" % total)

    if png:
        write_png(png, model, g0, g1, detD, detDh, pd_h, eps)
        print("\n  wrote %s" % png)
    return 0


def safe_simplify(terms, n, D, eps, margin):
    """Tang's order (ascending |p| per coefficient, sum |p| <= eps), but each drop is kept only
    if (1 - margin) D <= D^ <= (1 + margin) D at every grid point: D^ stays positive definite
    with margin, and the simplified kinetic energy stays within the margin of the true one for
    every velocity (so dropping negative terms cannot inflate the model either)."""
    dropped = {k: set() for k in terms}
    cand = []
    for key, ts in terms.items():
        km = max(abs(k) for k, _ in ts)
        for t, (k, _) in enumerate(ts):
            cand.append((abs(k) / km, key, t))
    cand.sort()
    spent = {k: 0.0 for k in terms}
    for p, key, t in cand:
        if spent[key] + p > eps + 1e-12 or len(dropped[key]) == len(terms[key]) - 1:
            continue
        dropped[key].add(t)
        Dh = assemble(terms, n, dropped)
        lam = gen_eig(Dh, D)
        if lam[..., 0].min() >= 1 - margin and lam[..., -1].max() <= 1 + margin:
            spent[key] += p
        else:
            dropped[key].discard(t)
    return dropped


def write_png(path, model, g0, g1, detD, detDh, pd_h, eps):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    j0, j1 = model["joints"]
    x = g0 * j0.get("scale", 1)
    y = g1 * j1.get("scale", 1)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
    lim = max(abs(detD).max(), abs(detDh).max())
    for a, Z, title in ((ax[0], detD, "Fig. 1: actual |D(q2, q3)|"), (ax[1], detDh, "Fig. 2: simplified |D^(q2, q3)|, eps = %g" % eps)):
        c = a.pcolormesh(x, y, Z.T, shading="auto", cmap="RdBu_r", vmin=-lim, vmax=lim)
        a.contour(x, y, Z.T, levels=[0], colors="k", linewidths=1.5)
        a.set_title(title)
        a.set_xlabel("%s [%s]" % (j0["name"], j0.get("unit", "")))
        a.set_ylabel("%s [%s]" % (j1["name"], j1.get("unit", "")))
        fig.colorbar(c, ax=a, label="oz^3 in^4")
    ax[2].pcolormesh(x, y, (~pd_h).T.astype(float), shading="auto", cmap="Greys", vmin=0, vmax=1.5)
    ax[2].set_title("Fig. 3: usable workspace (white), D^ not PD (grey): %.2f %%" % (100 * (1 - pd_h.mean())))
    ax[2].set_xlabel("%s [%s]" % (j0["name"], j0.get("unit", "")))
    ax[2].set_ylabel("%s [%s]" % (j1["name"], j1.get("unit", "")))
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def expand_urdf(urdf, dofs, axes, tool, fixed, samples=240):
    """The terms of D = M[dofs, dofs](q_axes) of our model, fitted on a trigonometric/polynomial
    basis (see the module doc). Returns a model dict like JPL."""
    import subprocess
    info = subprocess.run([tool, urdf], capture_output=True, text=True, check=True).stdout.splitlines()
    joints = []
    for line in info:
        f = line.split()
        if len(f) == 6 and f[0].isdigit():
            joints.append({"name": f[1], "type": f[2], "lo": float(f[3]), "hi": float(f[4])})
    n = len(joints)
    q0 = [0.0] * n
    for k, v in fixed.items():
        q0[k] = v
    ax = []
    for a in axes:
        j = joints[a]
        lo, hi = j["lo"], j["hi"]
        if not (math.isfinite(lo) and math.isfinite(hi)):
            lo, hi = -math.pi, math.pi
        rev = j["type"] == "revolute"
        nm = "q%d" % (a + 1)
        if rev:
            per = hi - lo >= 2 * math.pi - 1e-6
            if per:
                lo, hi = 0.0, 2 * math.pi
            basis = [("1", lambda x: 1.0), ("cos(%s)" % nm, math.cos), ("sin(%s)" % nm, math.sin),
                     ("cos(2*%s)" % nm, lambda x: math.cos(2 * x)), ("sin(2*%s)" % nm, lambda x: math.sin(2 * x))]
            ax.append(dict(name=nm, lo=lo, hi=hi, periodic=per, unit="deg", scale=180 / math.pi, basis=basis, idx=a))
        else:
            s_ = max(abs(lo), abs(hi))
            basis = [("1", lambda x: 1.0), ("(%s/%.6g)" % (nm, s_), lambda x, s_=s_: x / s_),
                     ("(%s/%.6g)**2" % (nm, s_), lambda x, s_=s_: (x / s_) ** 2)]
            ax.append(dict(name=nm, lo=lo, hi=hi, periodic=False, unit="m", scale=1.0, basis=basis, idx=a))
    rng = np.random.default_rng(7)
    rows, Ds = [], []
    for _ in range(samples):
        q = list(q0)
        for a in ax:
            q[a["idx"]] = rng.uniform(a["lo"], a["hi"])
        out = subprocess.run([tool, urdf, "--frictionless", "--q", ",".join("%.17g" % x for x in q)],
                             capture_output=True, text=True, check=True).stdout
        M = np.array(json.loads(out)["M"])
        Ds.append(M[np.ix_(dofs, dofs)])
        b0 = [f(q[ax[0]["idx"]]) for _, f in ax[0]["basis"]]
        b1 = [f(q[ax[1]["idx"]]) for _, f in ax[1]["basis"]]
        rows.append([u * v for u in b0 for v in b1])
    A = np.array(rows)
    names = []
    for e0, _ in ax[0]["basis"]:
        for e1, _ in ax[1]["basis"]:
            names.append("*".join(e for e in (e0, e1) if e != "1") or "1")
    entries, worst = {}, 0.0
    nd = len(dofs)
    for i in range(nd):
        for j in range(i, nd):
            y = np.array([D[i, j] for D in Ds])
            c, *_ = np.linalg.lstsq(A, y, rcond=None)
            worst = max(worst, float(np.abs(A @ c - y).max()))
            tol = 1e-6 * max(1.0, np.abs(c).max())   # fit noise and 9-digit URDF angles
            terms = [[float(k), names[t] + ("" if names[t] != "1" else " + 0*%s" % ax[0]["name"])]
                     for t, k in enumerate(c) if abs(k) > tol]
            if terms:
                entries["%d,%d" % (i + 1, j + 1)] = terms
    print("modelcheck: expanded M[%s] of %s on %d basis functions of %s, %s; fit residual %.1e" % (
        ",".join(str(d) for d in dofs), urdf, A.shape[1], ax[0]["name"], ax[1]["name"], worst))
    for a in ax:
        del a["basis"], a["idx"]
    return {"name": "%s, joints %s" % (urdf, ",".join(str(d + 1) for d in dofs)), "n": nd, "joints": ax,
            "entries": entries}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--eps", type=float, default=0.25, help="modelling tolerance epsilon (0 < eps < 1)")
    ap.add_argument("--png", default="", help="write det D / det D^ plots (Figs. 1-3) here")
    ap.add_argument("--margin", type=float, default=0.5, help="safe simplifier: require D^ >= (1 - margin) D")
    ap.add_argument("--grid", default="720x441", help="grid points q2 x q3")
    ap.add_argument("--model", default="", help="JSON model (default: the paper's JPL/Stanford arm)")
    ap.add_argument("--urdf", default="", help="expand this robot's M instead (needs armctl-model)")
    ap.add_argument("--dofs", default="0,1,2", help="with --urdf: joints of the block D (0-based)")
    ap.add_argument("--axes", default="1,2", help="with --urdf: the two joints D depends on (the grid)")
    ap.add_argument("--fixed", default="", help="with --urdf: other joints' values, e.g. 3=0.5,4=-1")
    ap.add_argument("--tool", default="build/bin/armctl-model", help="armctl-model binary")
    a = ap.parse_args()
    model = JPL
    if a.urdf:
        fixed = {int(k): float(v) for k, v in (kv.split("=") for kv in a.fixed.split(",") if kv)}
        model = expand_urdf(a.urdf, [int(x) for x in a.dofs.split(",")], [int(x) for x in a.axes.split(",")],
                            a.tool, fixed)
    elif a.model:
        with open(a.model) as f:
            model = json.load(f)
    g = tuple(int(v) for v in a.grid.split("x"))
    return report(model, a.eps, g, a.png, a.margin)


if __name__ == "__main__":
    sys.exit(main())
