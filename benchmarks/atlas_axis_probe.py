"""Which axis carries the atlas' interpolation error: runs at scenes that are off the grid
along one axis only.

At a light needle (m/M = 10 and 31.6, I = 1/16, where the held-out scenes of the first atlas
missed gamma_R by up to 0.83 %) the encounter DSMC runs at: a node (the node's value is
reproduced), alpha midway between two alpha nodes, I midway between two I nodes (log), and
m/M midway between two m/M nodes. Each is compared with the atlas' interpolation there
(``--atlas``, default the shipped one): relative difference and z in combined error bars.

Run (2-3 minutes a scene at the default 6e7 collisions, 16 replicas)::

    python benchmarks/atlas_axis_probe.py [--collisions 6e7] [--atlas PATH] > probe.jsonl

Measured on 2026-12-24 with the first atlas (format 1, no refinement; stored as
``benchmarks/atlas_axis_probe_2026-12-24.jsonl``): the node within 0.05 %, the alpha midpoint
-0.13 %, the m/M midpoint -0.11 %, the I midpoints -0.68 % (m/M 10) and -0.89 % (m/M 31.6), at
-5.9 and -7.9 combined error bars: the cubic through 4 inertias is what misses.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from needlebath import Scene, dsmc
from needlebath.validation import atlas as A
from needlebath.validation import predict as P

#: Near the log-midpoint of the first two I nodes (10^-1.0034; the runs of 2026-12-24 took 10^-1.0035)
I_MID = 10 ** -1.0035
#: (what the scene tests, alpha, m/M, I)
CASES = (("node", 0.7, 10.0, 1 / 16), ("alpha midpoint", 0.65, 10.0, 1 / 16), ("I midpoint", 0.7, 10.0, I_MID),
         ("m/M midpoint", 0.6, 10 ** 1.5, 1 / 16), ("I midpoint", 0.6, 10 ** 1.5, I_MID))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=6e7, help="collisions of each run (default 6e7)")
    ap.add_argument("--atlas", default=None, help="atlas file (default: the package's)")
    ap.add_argument("--seed", type=int, default=100, help="seed of the first run; the k-th gets seed + k")
    a = ap.parse_args(argv)
    atlas = A.Atlas.load(a.atlas) if a.atlas else P.default_atlas()
    for k, (what, alpha, m, i) in enumerate(CASES):
        t0 = time.process_time()
        r = dsmc.run(Scene(alpha, mass_ratio=m, inertia=i), int(a.collisions), replicas=16, seed=a.seed + k,
                     workers=1, operator="encounter")
        v = atlas.interpolate(alpha, m, i)
        out = {"case": what, "scene": [alpha, m, i], "collisions": int(a.collisions), "seed": a.seed + k,
               "cpu_seconds": time.process_time() - t0}
        for q in ("gamma_T", "gamma_R"):
            run, err = getattr(r, q).value, getattr(r, q).error
            at, at_err = float(getattr(v, q)), float(getattr(v, q + "_err"))
            out.update({q: run, q + "_err": err, "atlas_" + q: at, "atlas_" + q + "_err": at_err,
                        "relative_" + q: at / run - 1, "z_" + q: (at - run) / float(np.hypot(err, at_err))})
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
