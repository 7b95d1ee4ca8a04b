"""Benchmark of the event-driven MD: needle collisions per CPU second on one core, as a ratio
to the C yardstick of the exact DSMC run in the same round.

    python benchmarks/bench_md.py [--densities 1,0.1,0.01] [--boxes 20] [--window 10,60]
                                  [--modes implicit] [--collisions 2e5] [--alpha 0.9]
                                  [--rounds 2] [--workers 2] [--yardstick PATH] [--out FILE]

Each round runs the yardstick (``benchmarks/yardstick.py``: a plain C loop of the exact DSMC,
cc -O2, one thread, it times itself in CPU seconds) and then, per far-bath mode, one replica at each density
n L^2 in each window of ``--boxes`` (M = m, I = 1/12, restitution ``--alpha``), and at
n L^2 = 1 in each window of ``--window`` (the cost per collision in the largest over the
smallest); after a burn-in, ``--collisions`` timed collisions (regularised hops of sustained
contacts are not counted) in CPU seconds of the thread. It reports collisions per CPU
second and their ratio to the yardstick's, events per collision by kind, and with
``--workers 2`` the collisions per wall second of two replicas in two threads over one in
one thread. The machine is shared: the rounds are interleaved and each is reported, with
the median ratio. Compilation (or loading the numba cache) is timed separately; the bath
profile is sampled, as in a default run. Runs with any tree whose Replica takes
``(scene, box, walls, seed, collapse_speed, far_bath=...)`` (for side-by-side comparisons
run it with that tree's interpreter from outside the checkout).

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import threading
import time

import yardstick as ys  # benchmarks/yardstick.py, beside this script


def yardstick(source=ys.SOURCE):
    """The yardstick's collisions per CPU second (its default scene, 1e7 collisions)."""
    return ys.rate(ys.run(source=source))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=2e5, help="timed collisions per measurement")
    ap.add_argument("--alpha", type=float, default=0.9)
    ap.add_argument("--densities", type=str, default="1,0.1,0.01")
    ap.add_argument("--boxes", type=str, default="20")
    ap.add_argument("--window", type=str, default="10,60", help="windows compared at n L^2 = 1 ('' for none)")
    ap.add_argument("--modes", type=str, default="implicit")
    ap.add_argument("--rounds", type=int, default=2, help="repeat the whole set, interleaved")
    ap.add_argument("--workers", type=int, default=2, help="also time this many replicas in as many threads")
    ap.add_argument("--yardstick", type=str, default=str(ys.SOURCE), help="the yardstick's C source")
    ap.add_argument("--out", type=str, default=None, help="write the results as JSON")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    import numpy as np

    from needlebath.explicit_md import _layout
    from needlebath.explicit_md import solver as md
    from needlebath.explicit_md.replica import Replica
    from needlebath.result import VERSION
    from needlebath.scene import Scene
    t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    for mode in ("implicit", "explicit"):
        md._warm_up(mode)
    t_compile = time.perf_counter() - t0
    vc = md.DEFAULT_COLLAPSE_SPEED

    def replica(mode, density, box, seed=1):
        scene = Scene(args.alpha, mass_ratio=1.0, inertia=1 / 12, density=density)
        rep = Replica(scene, box, "thermal", np.random.SeedSequence(seed), vc, far_bath=mode)
        rep.advance(max(2000, md.default_burn_in(scene, box)))
        rep.reset_statistics()
        return rep

    def measure(mode, density, box, yard):
        rep = replica(mode, density, box)
        c0 = time.thread_time()
        rep.advance(int(args.collisions))
        dt = time.thread_time() - c0
        a = rep.acc
        c = a[_layout.A_COLL]
        per = {k: a[getattr(_layout, "A_" + k.upper())] / c for k in ("events", "walls", "wakes", "replan", "recentre")
               if hasattr(_layout, "A_" + k.upper())}
        r = {"far_bath": mode, "density": density, "box": box, "points": rep.tracked, "collisions": int(c),
             "cpu_seconds": dt, "collisions_per_cpu_second": c / dt, "ratio_to_yardstick": c / dt / yard,
             "microseconds_per_collision": 1e6 * dt / c, **{k + "_per_collision": v for k, v in per.items()}}
        print(f"{mode:8s} n L^2 = {density:<5g} box {box:3g} L: {c / dt:9.4g} collisions/CPU s = "
              f"{r['ratio_to_yardstick']:.4f} x yardstick ({r['microseconds_per_collision']:.2f} us each; "
              f"events/collision {per['events']:.2f}, re-centrings {per.get('recentre', 0):.2f})", flush=True)
        return r

    def threads(mode, k):
        """Collisions per wall second of k replicas (n L^2 = 1, 20 L) in k threads."""
        reps = [replica(mode, 1.0, 20.0, seed=s) for s in range(k)]
        n = int(args.collisions)
        t = time.perf_counter()
        ths = [threading.Thread(target=r.advance, args=(n,)) for r in reps]
        for th in ths:
            th.start()
        for th in ths:
            th.join()
        return sum(r.acc[_layout.A_COLL] for r in reps) / (time.perf_counter() - t)

    rows, yards, scaling = [], [], []
    window = [float(b) for b in args.window.split(",")] if args.window else []
    for rnd in range(args.rounds):
        yard = yardstick(args.yardstick)
        yards.append(yard)
        print(f"round {rnd}: yardstick {yard:.4g} collisions/CPU s", flush=True)
        for mode in args.modes.split(","):
            for dens in args.densities.split(","):
                for box in args.boxes.split(","):
                    rows.append(dict(measure(mode, float(dens), float(box), yard), round=rnd))
            for box in window:
                rows.append(dict(measure(mode, 1.0, box, yard), round=rnd, window=True))
            if args.workers > 1:
                one, many = threads(mode, 1), threads(mode, args.workers)
                scaling.append({"far_bath": mode, "round": rnd, "one": one, "many": many, "speedup": many / one})
                print(f"{mode}: {args.workers} replicas in {args.workers} threads: {many / one:.2f} x the "
                      f"collisions per wall second of one", flush=True)
    summary = {}
    for r in rows:
        key = (r["far_bath"], r["density"], r["box"])
        summary.setdefault(key, []).append(r["ratio_to_yardstick"])
    print("median over rounds (collisions per CPU second / yardstick's):")
    for (mode, dens, box), v in summary.items():
        print(f"  {mode:8s} n L^2 = {dens:<5g} box {box:3g} L: {statistics.median(v):.4f}")
    ratios = {}
    for mode in args.modes.split(","):
        for rnd in range(args.rounds):
            w = {r["box"]: r for r in rows if r.get("window") and r["far_bath"] == mode and r["round"] == rnd}
            if len(window) > 1 and all(b in w for b in window):
                ratios.setdefault(mode, []).append(w[max(window)]["microseconds_per_collision"]
                                                   / w[min(window)]["microseconds_per_collision"])
    for mode, rs in ratios.items():
        print(f"{mode}: cost per collision at n L^2 = 1, {max(window):g} L / {min(window):g} L window: "
              + ", ".join(f"{x:.2f}" for x in rs))
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    print(f"import {t_import:.2f} s, compile or cache load {t_compile:.2f} s" +
          (f"; load average {load[0]:.2f} on {os.cpu_count()} cores" if load else ""))
    out = {"benchmark": "md", "version": VERSION, "alpha": args.alpha, "rows": rows, "yardstick": yards,
           "window_ratio": ratios, "threads": scaling, "import_seconds": t_import, "compile_seconds": t_compile,
           "python": sys.version.split()[0], "load_average": load, "cpu_count": os.cpu_count()}
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
