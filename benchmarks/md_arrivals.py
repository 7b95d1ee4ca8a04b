"""What the MD's needle meets: the arrival measures against the equilibrium flux at its velocity.

    python benchmarks/md_arrivals.py [--collisions 4e5] [--replicas 4] [--seed 1] [--workers 1]
                                     [--out md_arrivals.json]

I = M L^2 / 12, default window and far bath. alpha = 0.5 and 0.9 with M = m at
n L^2 = 0.01, 0.1, 0.3, 1, 3, and alpha = 0.5 with m/M = 10 at n L^2 = 0.1, 0.3, 1. For each
scene (README, "explicit_md"): arrival_flux, arrival_temperature (all entries, fresh,
returning), returning_fraction and overlap_fraction, each with its error bar, and gamma_T,
gamma_R for reference.

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import pathlib

SCENES = [(a, 1.0, n) for a in (0.5, 0.9) for n in (0.01, 0.1, 0.3, 1.0, 3.0)] + \
         [(0.5, 10.0, n) for n in (0.1, 0.3, 1.0)]
COLUMNS = ("arrival_flux", "arrival_temperature", "arrival_temperature_fresh", "arrival_temperature_returning",
           "returning_fraction", "overlap_fraction", "gamma_T", "gamma_R")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=4e5)
    ap.add_argument("--replicas", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", type=str, default=None)
    args = ap.parse_args(argv)

    from needlebath import explicit_md
    from needlebath.result import VERSION
    from needlebath.scene import Scene

    heads = ("flux", "T_in", "T_fresh", "T_return", "returning", "overlapped", "gamma_T", "gamma_R")
    print("| alpha | m/M | n L^2 | " + " | ".join(heads) + " |")
    print("|---" * (3 + len(heads)) + "|")
    rows = []
    for alpha, mass_ratio, density in SCENES:
        s = Scene(alpha, mass_ratio=mass_ratio, inertia=1 / 12, density=density)
        r = explicit_md.run(s, int(args.collisions), replicas=args.replicas, seed=args.seed,
                            workers=args.workers, bath=False)
        row = {"alpha": alpha, "mass_ratio": mass_ratio, "density": density, "far_bath": r.far_bath,
               "box": r.box, "collisions": r.cost.collisions, "cpu_seconds": r.cost.cpu_seconds}
        cells = []
        for q in COLUMNS:
            e = getattr(r, q)
            row[q], row[q + "_err"] = e.value, e.error
            cells.append(f"{e.value:.4f}({1e4 * e.error:.0f})")
        rows.append(row)
        print(f"| {alpha} | {mass_ratio:g} | {density:g} | " + " | ".join(cells) + " |", flush=True)
    print("error bars in units of the last digit (1e-4); flux and T_* are ratios to the equilibrium "
          "flux at the needle's instantaneous velocity")
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps({"version": VERSION, "seed": args.seed,
                                                      "replicas": args.replicas, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
