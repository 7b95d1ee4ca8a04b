"""The law of the density correction: MD − encounter limit against n L^2, and which law the
data prefer.

For each needle (alpha, m/M; I = 1/12) the encounter limit (the exact dilute limit, n -> 0)
is computed once at high precision and the MD at several densities n L^2 <= N_MAX; then
y(n) - y0 (y = gamma_T or gamma_R, y0 the limit) is fitted by weighted least squares with

- ``linear``: y0 + a n,
- ``nlogn``:  y0 + a n + b n ln n (the form a 1/r wake of scattered points gives in two
  dimensions),
- ``quadratic``: y0 + a n + c n^2 (the next order of an analytic density expansion, the
  alternative to n ln n for a curvature over 0 < n L^2 <= 0.3),

the limit entering as the point n = 0 with its own error bar (so its error enters once).
The laws are compared by chi^2 (the nested F-test of the extra term b: its z = b / err(b))
and the Akaike criterion. Writes every point and fit to ``--out`` (JSON) as it goes and
prints a table; a re-run with the same ``--out`` resumes.

``--refine`` adds the runs of :data:`REFINE`: independent runs (other seeds) at n L^2 = 0.1
and of the limit, for the needles whose correction at 0.1 the first pass left below 3 sigma
but within reach; a point's value is then the inverse-variance mean of its runs (each run is
kept in ``runs``).

    python benchmarks/density_law.py --out density_law.json [--workers 2] [--quick] [--refine]

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

NEEDLES = ((0.5, 1.0), (0.9, 1.0), (0.5, 10.0), (0.5, 0.1))  # (alpha, m/M): M = m, light, heavy
DENSITIES = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3)
N_MAX = 0.3
# The second pass (--refine): (alpha, m/M) -> the runs added, in order, each (MD collisions at
# n L^2 = 0.1, encounter collisions of the limit). Sized from the pass before: the correction the
# fits predict at 0.1 over 3 is the combined error bar needed.
#  - alpha 0.9, M = m: gamma_T at -2.9 sigma (a 0.1 = -0.0013, err 0.00066 of which the MD 0.00063):
#    three times the MD's collisions bring the combined error to about 0.0004 (run 1). gamma_R
#    (-0.0008(7) after run 1; a 0.1 = -0.0002 linear, -0.0006 quadratic): run 2 brings the MD to
#    0.0002 and the limit to 0.00017; gamma_R then -0.0005(2) (-2.1 sigma): run 3 doubles both;
#  - the heavy needle (m/M = 0.1): a 0.1 = -0.0008 (gamma_T) and +0.0008 (gamma_R) against
#    errors 0.0013 (MD) and 0.00027 (limit): 31 times the MD and 3 times the limit give 0.00027
#    (run 1); gamma_T then -0.0004(3): run 2 (5 times the MD, 3.4 times the limit) gives 0.00014;
#  - alpha 0.5, M = m, gamma_T: -0.0002(8) at 0.1; a 0.1 = -0.0001 by the linear law but -0.0010 by
#    the quadratic one, which the first pass prefers (AIC -3.1): ten times the MD gives 0.0003.
# Left below 3 sigma after these (measured): alpha 0.5's gamma_T (0.0000(2)) and the heavy needle's
# gamma_T (-0.0002(1)); resolving a correction that small at 3 sigma needs a combined error below
# 7e-5, at least 4 times the CPU, and one that is zero cannot be resolved at all.
REFINE = {(0.9, 1.0): [(1.2e7, 0.0), (1.2e8, 1.2e8), (1.5e8, 1.6e8)], (0.5, 0.1): [(1.2e8, 8e7), (6e8, 2.9e8)], (0.5, 1.0): [(3.6e7, 0.0)]}
QUANTITIES = ("gamma_T", "gamma_R")


def combine(runs):
    """Inverse-variance mean of independent runs [{q: [value, error]}, ...] -> {q: [value, error]}."""
    out = {}
    for q in QUANTITIES:
        w = np.array([1.0 / r[q][1] ** 2 for r in runs])
        v = np.array([r[q][0] for r in runs])
        out[q] = [float(np.sum(w * v) / np.sum(w)), float(1.0 / math.sqrt(np.sum(w)))]
    return out


def add_run(point, run):
    """Append ``run`` to ``point``'s runs (the first pass's own numbers become its first run) and
    set the point's value to their inverse-variance mean; costs add."""
    if "runs" not in point:
        point["runs"] = [{k: point[k] for k in (*QUANTITIES, "cpu_seconds", "collisions") if k in point}]
    point["runs"].append(run)
    point.update(combine(point["runs"]))
    for k in ("cpu_seconds", "collisions"):
        if all(k in r for r in point["runs"]):
            point[k] = sum(r[k] for r in point["runs"])


def limit_run(alpha, mass_ratio, collisions, seed, workers):
    """The encounter limit (the exact dilute limit) in hops mode at the MD's v_c = 0.01, one model
    on both sides: {q: [value, error], cpu_seconds}."""
    from needlebath import Scene, dsmc
    e = dsmc.run(Scene(alpha, mass_ratio=mass_ratio), int(collisions), replicas=16, seed=seed, workers=workers,
                 operator="encounter", collapse="hops", collapse_speed=0.01)
    return {**{q: [getattr(e, q).value, getattr(e, q).error] for q in QUANTITIES}, "cpu_seconds": e.cost.cpu_seconds}


def md_run(alpha, mass_ratio, density, collisions, seed, workers):
    """The MD at n L^2 = ``density``, v_c = 0.01: {q: [value, error], cpu_seconds, collisions}."""
    from needlebath import Scene, explicit_md
    r = explicit_md.run(Scene(alpha, mass_ratio=mass_ratio, density=density), int(collisions), replicas=16,
                        seed=seed, workers=workers, collapse_speed=0.01)
    return {**{q: [getattr(r, q).value, getattr(r, q).error] for q in QUANTITIES},
            "cpu_seconds": r.cost.cpu_seconds, "collisions": r.cost.collisions}


def fit(ns, ys, es, y0, e0, law):
    """Weighted least squares of y - (y0 at n = 0) by ``law``; returns the coefficients, their
    errors, chi^2 and dof (the limit is the data point (0, y0, e0), the intercept free)."""
    n = np.array([0.0] + list(ns))
    y = np.array([y0] + list(ys))
    s = np.array([e0] + list(es))
    cols = [np.ones_like(n), n]
    if law == "nlogn":
        with np.errstate(divide="ignore", invalid="ignore"):
            cols.append(np.where(n > 0, n * np.log(n), 0.0))
    elif law == "quadratic":
        cols.append(n ** 2)
    A = np.stack(cols, axis=1)
    w = 1.0 / s ** 2
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    beta = cov @ (A.T @ (w * y))
    chi2 = float(np.sum(w * (y - A @ beta) ** 2))
    dof = len(n) - len(beta)
    return {"law": law, "coefficients": beta.tolist(), "errors": np.sqrt(np.diag(cov)).tolist(),
            "chi2": chi2, "dof": dof, "aic": chi2 + 2 * len(beta)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="density_law.json")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--md-collisions", type=float, default=4e6, help="MD collisions per point at n L^2 = 0.1")
    p.add_argument("--encounter-collisions", type=float, default=4e7)
    p.add_argument("--quick", action="store_true", help="a tenth of the collisions (a smoke run)")
    p.add_argument("--refine", action="store_true", help="add the independent runs of REFINE (see the docstring)")
    args = p.parse_args(argv)

    scale = 0.1 if args.quick else 1.0
    done = json.load(open(args.out)) if os.path.exists(args.out) else {"points": {}}

    def save():
        tmp = args.out + ".tmp"
        json.dump(done, open(tmp, "w"), indent=1)
        os.replace(tmp, args.out)

    for a, m in NEEDLES:
        key = f"alpha={a:g} m/M={m:g}"
        pts = done["points"].setdefault(key, {})
        if "limit" not in pts:
            t0 = time.time()
            pts["limit"] = limit_run(a, m, args.encounter_collisions * scale, args.seed, args.workers)
            save()
            print(f"{key}: limit {pts['limit']} ({time.time() - t0:.0f} s)", flush=True)
        for n in DENSITIES:
            k = f"{n:g}"
            if k in pts:
                continue
            t0 = time.time()
            # error bars of the MD grow like 1/sqrt(collisions): fewer at small n, where the
            # correction is small but so is the cost per collision's spread
            N = int(args.md_collisions * scale * max(1.0, math.sqrt(0.1 / n)))
            pts[k] = md_run(a, m, n, N, args.seed, args.workers)
            save()
            print(f"{key} n={k}: {pts[k]} ({time.time() - t0:.0f} s)", flush=True)
    if args.refine:
        for i, ((a, m), stages) in enumerate(REFINE.items()):
            pts = done["points"][f"alpha={a:g} m/M={m:g}"]
            for j, (n_md, n_enc) in enumerate(stages):
                seed = args.seed + 1 + i + 10 * j  # an independent stream for each added run
                # the point's runs: the first pass's own, then one per stage that adds to it
                wanted = 2 + sum(1 for s in stages[:j] if s[1])
                if n_enc and len(pts["limit"].get("runs", [None])) < wanted:
                    t0 = time.time()
                    add_run(pts["limit"], {**limit_run(a, m, n_enc * scale, seed, args.workers), "seed": seed})
                    save()
                    print(f"alpha={a:g} m/M={m:g}: limit refined {pts['limit']['gamma_T']} {pts['limit']['gamma_R']} "
                          f"({time.time() - t0:.0f} s)", flush=True)
                wanted = 2 + sum(1 for s in stages[:j] if s[0])
                if n_md and len(pts["0.1"].get("runs", [None])) < wanted:
                    t0 = time.time()
                    add_run(pts["0.1"], {**md_run(a, m, 0.1, n_md * scale, seed, args.workers), "seed": seed})
                    save()
                    print(f"alpha={a:g} m/M={m:g} n=0.1: refined {pts['0.1']['gamma_T']} {pts['0.1']['gamma_R']} "
                          f"({time.time() - t0:.0f} s)", flush=True)
    fits = {}
    for key, pts in done["points"].items():
        ns = sorted(float(k) for k in pts if k != "limit" and float(k) <= N_MAX)
        for q in QUANTITIES:
            y0, e0 = pts["limit"][q]
            ys = [pts[f"{n:g}"][q][0] for n in ns]
            es = [pts[f"{n:g}"][q][1] for n in ns]
            lin, nln = fit(ns, ys, es, y0, e0, "linear"), fit(ns, ys, es, y0, e0, "nlogn")
            quad = fit(ns, ys, es, y0, e0, "quadratic")
            b, eb = nln["coefficients"][2], nln["errors"][2]
            at = ns.index(0.1) if 0.1 in ns else None
            fits[f"{key} {q}"] = {
                "limit": [y0, e0], "densities": ns, "linear": lin, "nlogn": nln, "quadratic": quad,
                "nlogn_term_z": b / eb, "delta_aic": nln["aic"] - lin["aic"],
                "quadratic_term_z": quad["coefficients"][2] / quad["errors"][2],
                "delta_aic_quadratic": quad["aic"] - lin["aic"],
                "correction_at_0.1_sigma": (None if at is None else
                                            (ys[at] - y0) / math.hypot(es[at], e0)),
            }
    done["fits"] = fits
    save()
    print(f"{'needle, quantity':32s} {'MD-limit at 0.1':>24s} {'linear a (chi2/dof)':>28s} "
          f"{'n ln n: b (z), dAIC':>24s} {'n^2: c (z), dAIC':>24s}")
    for k, f in fits.items():
        lin, nln, quad = f["linear"], f["nlogn"], f["quadratic"]
        pts = done["points"][k.rsplit(" ", 1)[0]]
        q = k.rsplit(" ", 1)[1]
        d = pts["0.1"][q][0] - pts["limit"][q][0] if "0.1" in pts else float("nan")
        e = math.hypot(pts["0.1"][q][1], pts["limit"][q][1]) if "0.1" in pts else float("nan")
        print(f"{k:32s} {d:+.5f}({e:.5f}) {f['correction_at_0.1_sigma'] or float('nan'):+5.1f}s "
              f"{lin['coefficients'][1]:+.4f}({lin['errors'][1]:.4f}) ({lin['chi2']:.1f}/{lin['dof']}) "
              f"{nln['coefficients'][2]:+.4f}({nln['errors'][2]:.4f}) {f['nlogn_term_z']:+4.1f} {f['delta_aic']:+5.1f} "
              f"{quad['coefficients'][2]:+.4f}({quad['errors'][2]:.4f}) {f['quadratic_term_z']:+4.1f} "
              f"{f['delta_aic_quadratic']:+5.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
