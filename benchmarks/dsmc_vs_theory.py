"""DSMC against the Gaussian-ansatz theory on the paper's scenes (Viot & Talbot 2004,
Figs 2-4): I = 1/12 and 1/16 with M = m for alpha = 0, 0.1, ..., 1, and alpha = 0.9 with
m/M = 0.01, 0.1, 1, 10, 100 (I = 1/12).

usage: python benchmarks/dsmc_vs_theory.py [--collisions 2e7] [--replicas 8] [--seed 1]
                                           [--workers 2] [--density 1] [--rate exact]
                                           [--out dsmc_vs_theory.json]
Prints a table (deviation in % and in units of the DSMC error bar) and writes JSON.

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from needlebath import dsmc
from needlebath import theory
from needlebath.result import jsonable
from needlebath.scene import Scene


def paper_scenes(density=1.0):
    scenes = []
    for inertia, label in ((1 / 12, "I=1/12, m/M=1"), (1 / 16, "I=1/16, m/M=1")):
        for i in range(11):
            scenes.append((label, Scene(i / 10, 1.0, inertia, density)))
    for m in (0.01, 0.1, 1.0, 10.0, 100.0):
        scenes.append(("alpha=0.9, I=1/12", Scene(0.9, m, 1 / 12, density)))
    return scenes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=2e7)
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--density", type=float, default=1.0)
    ap.add_argument("--rate", default="exact", choices=dsmc.RATES)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    rows = []
    head = (f"{'family':18s} {'alpha':>5s} {'m/M':>6s} {'I':>7s} | {'gamma_T dsmc':>20s} {'theory':>8s} "
            f"{'dev %':>7s} {'dev/err':>7s} | {'gamma_R dsmc':>20s} {'theory':>8s} {'dev %':>7s} {'dev/err':>7s}")
    print(head)
    print("-" * len(head))
    t0 = time.perf_counter()
    for label, scene in paper_scenes(args.density):
        r = dsmc.run(scene, int(args.collisions), replicas=args.replicas, seed=args.seed,
                     workers=args.workers, rate=args.rate)
        th = theory.solve(scene)
        row = {"family": label, "scene": scene.to_dict(), "dsmc": r.to_dict(),
               "theory": {"gamma_T": th.gamma_T, "gamma_R": th.gamma_R}}
        cells = []
        for q, th_v in (("gamma_T", th.gamma_T), ("gamma_R", th.gamma_R)):
            est = getattr(r, q)
            dev = est.value - th_v
            row[q + "_deviation"] = dev
            row[q + "_relative_deviation"] = dev / th_v
            cells.append(f"{est.value:9.5f} +- {est.error:7.5f} {th_v:8.5f} {100 * dev / th_v:+7.3f} "
                         f"{dev / est.error if est.error > 0 else float('nan'):+7.1f}")
        print(f"{label:18s} {scene.alpha:5.2f} {scene.mass_ratio:6.3g} {scene.inertia:7.4f} | "
              + " | ".join(cells), flush=True)
        rows.append(row)
    print(f"# {len(rows)} scenes, {args.collisions:.3g} collisions each, {args.replicas} replicas, "
          f"seed {args.seed}, density {args.density:g}, rate {args.rate}: {time.perf_counter() - t0:.0f} s")
    if args.out:
        Path(args.out).write_text(json.dumps(jsonable({"args": vars(args), "rows": rows}), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
