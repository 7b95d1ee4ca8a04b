"""Speed of the encounter operator against the explicit MD on the same scene, in one run.

    python benchmarks/bench_encounter.py [--collisions 2e6] [--md-collisions 2e5]
                                         [--rounds 3] [--seed 1] [--out bench_encounter.json]

Scene: alpha = 0.9, M = m, I = M L^2 / 12; the MD at n L^2 = 0.1 (the encounter operator
does not depend on n). One core (workers = 1, one replica each), after a warm-up that
compiles both. Rounds alternate the two methods, so a change of machine load hits both;
the ratio is that of the medians of CPU-time rates:

* encounter collisions per CPU second, where a collision is an encounter with at least
  one contact (what ``dsmc.run(..., operator="encounter")`` counts), against the MD's
  needle collisions (hops excluded) per CPU second: the ratio the encounter operator is held to (>= 10);
* the same per MD-defined collision (the encounter's non-hop contacts, which is what the
  MD's ``collisions`` counts), a contact-for-contact comparison.

The JSON (``--out``) records the version, scene, both rates per round, the ratios and the
machine load (os.getloadavg before and after, and the cores).

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=2e6, help="encounter collisions per round")
    ap.add_argument("--md-collisions", type=float, default=2e5, help="MD collisions per round")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=str, default=None)
    args = ap.parse_args(argv)

    from needlebath import Scene, dsmc, explicit_md
    from needlebath.result import VERSION

    scene = Scene(0.9, mass_ratio=1.0, inertia=1 / 12, density=0.1)
    load0 = os.getloadavg()
    # warm-up: compile (or load) both kernels
    dsmc.run(scene, 10_000, replicas=1, seed=0, workers=1, operator="encounter")
    explicit_md.run(scene, 2_000, replicas=1, seed=0, workers=1)
    rounds = []
    for k in range(args.rounds):
        enc = dsmc.run(scene, int(args.collisions), replicas=1, seed=args.seed + k, workers=1,
                       operator="encounter")
        md = explicit_md.run(scene, int(args.md_collisions), replicas=1, seed=args.seed + k, workers=1)
        enc_rate = enc.cost.collisions / enc.cost.cpu_seconds
        # the encounter's MD-defined collisions per encounter with a contact: contacts per
        # encounter = collisions (1 + hops per collision)
        per = enc.contacts_per_encounter.value / (1.0 + enc.hops_per_collision.value)
        md_rate = md.cost.collisions / md.cost.cpu_seconds
        row = {"encounter_collisions_per_cpu_second": enc_rate,
               "encounter_md_collisions_per_cpu_second": enc_rate * per,
               "md_collisions_per_cpu_second": md_rate,
               "encounter_cpu_seconds": enc.cost.cpu_seconds, "md_cpu_seconds": md.cost.cpu_seconds,
               "encounter_wall_seconds": enc.cost.wall_seconds, "md_wall_seconds": md.cost.wall_seconds,
               "md_collisions_per_encounter_collision": per,
               "encounter_gamma_T": enc.gamma_T.value, "encounter_gamma_R": enc.gamma_R.value,
               "md_gamma_T": md.gamma_T.value, "md_gamma_R": md.gamma_R.value}
        rounds.append(row)
        print(f"round {k}: encounter {enc_rate:.4g} coll/s ({enc_rate * per:.4g} MD-defined), "
              f"MD {md_rate:.4g} coll/s: ratio {enc_rate / md_rate:.1f} ({enc_rate * per / md_rate:.1f})",
              flush=True)
    med = {key: statistics.median(r[key] for r in rounds) for key in rounds[0]}
    ratio = med["encounter_collisions_per_cpu_second"] / med["md_collisions_per_cpu_second"]
    ratio_md_def = med["encounter_md_collisions_per_cpu_second"] / med["md_collisions_per_cpu_second"]
    load1 = os.getloadavg()
    print(f"median: encounter {med['encounter_collisions_per_cpu_second']:.4g} collisions/s, "
          f"MD {med['md_collisions_per_cpu_second']:.4g} collisions/s (n L^2 = 0.1), one core")
    print(f"ratio encounter / MD = {ratio:.1f} (target >= 10); per MD-defined collision {ratio_md_def:.1f}; "
          f"load {load0[0]:.2f} -> {load1[0]:.2f} on {os.cpu_count()} cores")
    out = {"benchmark": "bench_encounter", "version": VERSION, "scene": scene.to_dict(),
           "md_density": scene.density, "collisions": args.collisions, "md_collisions": args.md_collisions,
           "rounds": rounds, "median": med, "ratio": ratio, "ratio_per_md_collision": ratio_md_def,
           "target_ratio": 10.0, "timing": "CPU seconds of the calling thread (workers = 1)",
           "machine": {"loadavg_before": load0, "loadavg_after": load1, "cpu_count": os.cpu_count(),
                       "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}}
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
