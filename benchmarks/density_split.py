"""The density split at higher precision than the quick report: the four rungs of the 2 x 2
(returns off/on x overlaps off/on: encounter limit, fed rung, overlap-only MD, MD) at chosen
needles and densities, and the parts of MD − encounter (``validation.ladder.split_density``).

Run (from a checkout, with the package installed)::

    python benchmarks/density_split.py --out split.json [--md-collisions 2e6] [--seed 2026] [--densities 0.1,1]

Writes one JSON object: the parameters, and per needle and density the four records' gamma
values and errors, the fed rung's targets and own measured arrivals, and the split
(``total``, ``bath``, ``overlap``, ``correlation``, ``remainder``, each {value, err} per
gamma), plus the CPU seconds of each run.
"""

from __future__ import annotations

import argparse
import json
import time

from needlebath import VERSION, Scene, dsmc, explicit_md
from needlebath.dsmc.arrivals import MD_FIELDS, from_record, input_error
from needlebath.validation.ladder import QUANTITIES, split_carrier, split_density

#: (alpha, m/M) of the needles, I = 1/12: alpha = 0.5 M = m (its rotational deficit and the
#: sign change of its gamma_T), the light needle m/M = 10 (its translational excess).
NEEDLES = ((0.5, 1.0), (0.5, 10.0))

def _values(rec):
    return {q: {"value": rec[q], "err": rec[f"{q}_err"]} for q, _ in QUANTITIES}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="JSON file to write")
    ap.add_argument("--md-collisions", type=float, default=2e6, help="collisions of each MD run (default 2e6)")
    ap.add_argument("--encounter-collisions", type=float, default=4e6,
                    help="collisions of each encounter and fed run (default 4e6)")
    ap.add_argument("--replicas", type=int, default=16, help="replicas of every run (default 16)")
    ap.add_argument("--seed", type=int, default=2026, help="root seed (default 2026)")
    ap.add_argument("--densities", default="0.1,1", help="n L^2 of the MD, comma-separated (default 0.1,1)")
    ap.add_argument("--workers", type=int, default=2, help="threads (default 2)")
    a = ap.parse_args(argv)
    nmd, nenc = int(a.md_collisions), int(a.encounter_collisions)
    kw = dict(replicas=a.replicas, workers=a.workers)
    out = {"version": VERSION, "seed": a.seed, "md_collisions": nmd, "encounter_collisions": nenc,
           "replicas": a.replicas, "points": []}
    seed = a.seed
    for alpha, m in NEEDLES:
        base = Scene(alpha, mass_ratio=m)
        enc = dsmc.run(base, nenc, seed=seed, operator="encounter", **kw).to_dict()
        seed += 1
        for n in [float(x) for x in a.densities.split(",")]:
            scene = Scene(alpha, mass_ratio=m, density=n)
            t0 = time.process_time()
            md = explicit_md.run(scene, nmd, seed=seed, **kw).to_dict()
            ovl = explicit_md.run(scene, nmd, seed=seed + 1, returns=False, **kw).to_dict()
            arrivals = from_record(md)
            fed = dsmc.run(base, nenc, seed=seed + 2, operator="encounter", arrivals=arrivals, **kw).to_dict()
            seed += 3
            in_err = {q: input_error(md, arrivals, fed[q]) for q, _ in QUANTITIES}
            split = split_density(md, enc, fed, in_err, ovl)
            point = {"scene": scene.to_dict(), "encounter": _values(enc), "fed": _values(fed), "md": _values(md),
                     "overlap_md": _values(ovl), "fed_input_err": in_err, "arrivals": arrivals.to_dict(),
                     "fed_arrivals": {k: (fed[v], fed[f"{v}_err"]) for k, v in MD_FIELDS.items()},
                     "split": split, "carrier": {q: split_carrier(split, q) for q, _ in QUANTITIES},
                     "cpu_seconds": {"md": md["cpu_seconds"], "overlap_md": ovl["cpu_seconds"],
                                     "fed": fed["cpu_seconds"], "encounter": enc["cpu_seconds"]},
                     "lookback_overflows": [md["diagnostics"].get("lookback_overflows"),
                                            ovl["diagnostics"].get("lookback_overflows")],
                     "process_seconds": time.process_time() - t0}
            out["points"].append(point)
            print(f"alpha={alpha:g} m/M={m:g} n={n:g}: " + "; ".join(
                f"{q} " + ", ".join(f"{p} {split[p][q]['value']:+.4f}({1e4 * split[p][q]['err']:.0f})"
                                    for p in ("total", "bath", "overlap", "correlation")) for q, _ in QUANTITIES),
                  flush=True)
            with open(a.out, "w") as f:
                json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
