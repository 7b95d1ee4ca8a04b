"""Exact thinning against the paper's frozen-rate DSMC as the bath density changes.

usage: python benchmarks/dsmc_frozen_density.py [--collisions 4e6] [--replicas 8] [--seed 1]
                                                [--alpha 0.5] [--out FILE]
In the exact Boltzmann equation the density only sets the collision rate relative to the
needle's rotation; the frozen rate (waiting time from the rate at the start of the flight)
adds an error that depends on it. Prints gamma_T, gamma_R of both methods per density.

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from needlebath import dsmc
from needlebath import theory
from needlebath.result import jsonable
from needlebath.scene import Scene


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=4e6)
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--alpha", type=float, default=0.5)
    ap.add_argument("--densities", default="0.01,0.1,1,10,100")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    th = theory.solve(Scene(args.alpha))
    print(f"alpha = {args.alpha}, m/M = 1, I = 1/12; theory gamma_T = {th.gamma_T:.5f}, gamma_R = {th.gamma_R:.5f}")
    print(f"{'n L^2':>7s} {'rate':>6s} | {'gamma_T':>20s} {'tau_T (coll)':>12s} | {'gamma_R':>20s}")
    rows = []
    for n in (float(x) for x in args.densities.split(",")):
        for rate in dsmc.RATES:
            r = dsmc.run(Scene(args.alpha, density=n), int(args.collisions), replicas=args.replicas,
                         seed=args.seed, workers=None, rate=rate)
            print(f"{n:7g} {rate:>6s} | {r.gamma_T.value:9.5f} +- {r.gamma_T.error:7.5f} "
                  f"{r.autocorrelation_time['gamma_T'].collisions:12.1f} | "
                  f"{r.gamma_R.value:9.5f} +- {r.gamma_R.error:7.5f}", flush=True)
            rows.append(r.to_dict())
    if args.out:
        Path(args.out).write_text(json.dumps(jsonable(rows), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
