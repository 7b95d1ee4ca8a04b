"""The explicit MD next to the exact Boltzmann equation (DSMC), with the diagnostics of the
difference in one table.

    python benchmarks/md_vs_dsmc.py [--collisions 2e6] [--replicas 8] [--seed 1] [--workers 1]
                                    [--far-bath implicit|explicit] [--out md_vs_dsmc.json]

M = m, I = M L^2 / 12, alpha = 0.5 and 0.9, n L^2 = 0.1 and 1. For each scene: gamma_T and
gamma_R from the MD (default window and far bath) and the DSMC (5x the MD's collisions),
their difference in combined standard errors, the recollision fraction, the fraction of
time in sustained contact, and the bath's temperature and density in the innermost
annuli around the needle (r < 0.25 L and 0.25 < r < 0.5 L).

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=2e6)
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--far-bath", choices=("implicit", "explicit"), default=None)
    ap.add_argument("--out", type=str, default=None)
    args = ap.parse_args(argv)

    import numpy as np

    from needlebath import dsmc
    from needlebath import explicit_md
    from needlebath.result import VERSION
    from needlebath.scene import Scene

    rows = []
    print("| alpha | n L^2 | gamma_T MD | DSMC | dev | gamma_R MD | DSMC | dev | recoll. | contact | "
          "T(r<0.25) | n(r<0.25) | MD coll/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for alpha in (0.5, 0.9):
        for density in (0.1, 1.0):
            s = Scene(alpha, mass_ratio=1.0, inertia=1 / 12, density=density)
            t0 = time.perf_counter()
            r = explicit_md.run(s, int(args.collisions), replicas=args.replicas, seed=args.seed,
                                workers=args.workers, far_bath=args.far_bath)
            t_md = time.perf_counter() - t0
            d = dsmc.run(s, int(5 * args.collisions), replicas=args.replicas, seed=args.seed,
                         workers=args.workers)

            def dev(a, b):
                return (a.value - b.value) / math.hypot(a.error, b.error)

            b = r.bath
            # annuli of 0.125 L (20 bins out to 2.5 L): r < 0.25 is the first two, weighted by area
            area = np.array([1.0, 3.0])
            n_in = float(np.sum(area * b.density[:2]) / area.sum())
            w = area * b.density[:2]
            t_in = float(np.sum(w * b.temperature[:2]) / w.sum())
            row = {"alpha": alpha, "density": density, "far_bath": r.far_bath, "box": r.box,
                   "gamma_T_md": r.gamma_T.value, "gamma_T_md_err": r.gamma_T.error,
                   "gamma_T_dsmc": d.gamma_T.value, "gamma_T_dsmc_err": d.gamma_T.error,
                   "gamma_R_md": r.gamma_R.value, "gamma_R_md_err": r.gamma_R.error,
                   "gamma_R_dsmc": d.gamma_R.value, "gamma_R_dsmc_err": d.gamma_R.error,
                   "dev_T_sigma": dev(r.gamma_T, d.gamma_T), "dev_R_sigma": dev(r.gamma_R, d.gamma_R),
                   "recollision_fraction": r.recollision_fraction.value,
                   "recollision_fraction_err": r.recollision_fraction.error,
                   "contact_time_fraction": r.contact_time_fraction.value,
                   "bath_temperature_r_lt_0.25": t_in, "bath_density_r_lt_0.25": n_in,
                   "md_seconds": t_md, "md_collisions_per_second": r.cost.collisions_per_second}
            rows.append(row)
            print(f"| {alpha} | {density} | {r.gamma_T.value:.4f}({1e4 * r.gamma_T.error:.0f}) | "
                  f"{d.gamma_T.value:.4f}({1e4 * d.gamma_T.error:.0f}) | {row['dev_T_sigma']:+.1f} s | "
                  f"{r.gamma_R.value:.4f}({1e4 * r.gamma_R.error:.0f}) | "
                  f"{d.gamma_R.value:.4f}({1e4 * d.gamma_R.error:.0f}) | {row['dev_R_sigma']:+.1f} s | "
                  f"{100 * r.recollision_fraction.value:.1f} % | {100 * r.contact_time_fraction.value:.2f} % | "
                  f"{t_in:.3f} | {n_in:.3f} | {r.cost.collisions_per_second:.3g} |", flush=True)
    out = {"benchmark": "md_vs_dsmc", "version": VERSION, "collisions": args.collisions,
           "replicas": args.replicas, "seed": args.seed, "rows": rows}
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
