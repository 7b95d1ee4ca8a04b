"""The law of the density correction: MD − encounter limit against n L^2, and which law the
data prefer.

For each needle (alpha, m/M; I = 1/12) the encounter limit (the exact dilute limit, n -> 0)
is computed once at high precision and the MD at several densities n L^2 <= N_MAX; then
y(n) - y0 (y = gamma_T or gamma_R, y0 the limit) is fitted by weighted least squares with

- ``linear``: y0 + a n,
- ``nlogn``:  y0 + a n + b n ln n (the form a 1/r wake of scattered points gives in two
  dimensions),

the limit entering as the point n = 0 with its own error bar (so its error enters once).
The laws are compared by chi^2 (the nested F-test of the extra term b: its z = b / err(b))
and the Akaike criterion. Writes every point and fit to ``--out`` (JSON) as it goes and
prints a table; a re-run with the same ``--out`` resumes.

    python benchmarks/density_law.py --out density_law.json [--workers 2] [--quick]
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
    args = p.parse_args(argv)
    from needlebath import Scene, dsmc, explicit_md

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
            e = dsmc.run(Scene(a, mass_ratio=m), int(args.encounter_collisions * scale), replicas=16,
                         seed=args.seed, workers=args.workers, operator="encounter", collapse="hops",
                         collapse_speed=0.01)  # the MD's v_c below: one model on both sides
            pts["limit"] = {q: [getattr(e, q).value, getattr(e, q).error] for q in ("gamma_T", "gamma_R")}
            pts["limit"]["cpu_seconds"] = e.cost.cpu_seconds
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
            r = explicit_md.run(Scene(a, mass_ratio=m, density=n), N, replicas=16, seed=args.seed,
                                workers=args.workers, collapse_speed=0.01)
            pts[k] = {q: [getattr(r, q).value, getattr(r, q).error] for q in ("gamma_T", "gamma_R")}
            pts[k]["cpu_seconds"] = r.cost.cpu_seconds
            pts[k]["collisions"] = r.cost.collisions
            save()
            print(f"{key} n={k}: {pts[k]} ({time.time() - t0:.0f} s)", flush=True)
    fits = {}
    for key, pts in done["points"].items():
        ns = sorted(float(k) for k in pts if k != "limit" and float(k) <= N_MAX)
        for q in ("gamma_T", "gamma_R"):
            y0, e0 = pts["limit"][q]
            ys = [pts[f"{n:g}"][q][0] for n in ns]
            es = [pts[f"{n:g}"][q][1] for n in ns]
            lin, nln = fit(ns, ys, es, y0, e0, "linear"), fit(ns, ys, es, y0, e0, "nlogn")
            b, eb = nln["coefficients"][2], nln["errors"][2]
            at = ns.index(0.1) if 0.1 in ns else None
            fits[f"{key} {q}"] = {
                "limit": [y0, e0], "densities": ns, "linear": lin, "nlogn": nln,
                "nlogn_term_z": b / eb, "delta_aic": nln["aic"] - lin["aic"],
                "correction_at_0.1_sigma": (None if at is None else
                                            (ys[at] - y0) / math.hypot(es[at], e0)),
            }
    done["fits"] = fits
    save()
    print(f"{'needle, quantity':32s} {'MD-limit at 0.1 (sigma)':>24s} {'linear a (chi2/dof)':>28s} "
          f"{'n ln n: a, b (chi2/dof)':>44s} {'b/err':>7s} {'dAIC':>6s}")
    for k, f in fits.items():
        lin, nln = f["linear"], f["nlogn"]
        print(f"{k:32s} {f['correction_at_0.1_sigma'] or float('nan'):24.1f} "
              f"{lin['coefficients'][1]:+.4f}({lin['errors'][1]:.4f}) ({lin['chi2']:.1f}/{lin['dof']}) "
              f"{nln['coefficients'][1]:+.4f}({nln['errors'][1]:.4f}) {nln['coefficients'][2]:+.4f}"
              f"({nln['errors'][2]:.4f}) ({nln['chi2']:.1f}/{nln['dof']}) {f['nlogn_term_z']:7.1f} "
              f"{f['delta_aic']:6.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
