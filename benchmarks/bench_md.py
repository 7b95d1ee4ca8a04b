"""Benchmark of the event-driven MD: needle collisions per second on one core.

    python benchmarks/bench_md.py [--collisions 200000] [--alpha 0.9] [--modes implicit,explicit]
                                  [--rounds 1] [--out bench_md.json]

Runs one replica at n L^2 = 1 (M = m, I = 1/12) in windows of 10, 20, 40 and 60 L for each
far-bath mode (``implicit``: only the points near the needle are simulated; ``explicit``:
every point of the window), after a burn-in, and reports collisions per second
(regularised hops of sustained contacts are not counted as collisions), events per
collision by kind, and per mode the cost per collision in the 60 L window over the 10 L
window, all measured in the same run (with ``--rounds K`` the whole set is repeated K
times, interleaved, and each round is reported: the machine is shared and noisy).
Compilation (or loading the numba cache) is timed separately. The bath profile is sampled,
as in a default run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=2e5, help="timed collisions per box")
    ap.add_argument("--alpha", type=float, default=0.9)
    ap.add_argument("--density", type=float, default=1.0)
    ap.add_argument("--boxes", type=str, default="10,20,40,60")
    ap.add_argument("--modes", type=str, default="implicit,explicit")
    ap.add_argument("--rounds", type=int, default=1, help="repeat the whole set, interleaved")
    ap.add_argument("--out", type=str, default=None, help="write the results as JSON")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    import numpy as np

    from needlebath.explicit_md import _layout as L
    from needlebath.explicit_md import solver as md
    from needlebath.result import VERSION
    from needlebath.scene import Scene
    t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    for mode in ("implicit", "explicit"):
        md._warm_up(mode)
    t_compile = time.perf_counter() - t0

    scene = Scene(args.alpha, mass_ratio=1.0, inertia=1 / 12, density=args.density)
    def measure(mode, box):
        rep = md.Replica(scene, box, "thermal", np.random.SeedSequence(1), md.DEFAULT_COLLAPSE_SPEED,
                         far_bath=mode)
        rep.advance(max(2000, md.default_burn_in(scene, box)))
        rep.reset_statistics()
        t0 = time.perf_counter()
        rep.advance(int(args.collisions))
        dt = time.perf_counter() - t0
        a = rep.acc
        c = a[L.A_COLL]
        r = {
            "far_bath": mode, "box": box, "points": rep.tracked, "collisions": int(c), "seconds": dt,
            "collisions_per_second": c / dt, "microseconds_per_collision": 1e6 * dt / c,
            "events_per_collision": a[L.A_EVENTS] / c, "wall_events_per_collision": a[L.A_WALLS] / c,
            "wakeups_per_collision": a[L.A_WAKES] / c, "hops_per_collision": a[L.A_REG] / c,
            "replans_per_collision": a[L.A_REPLAN] / c, "recentrings_per_collision": a[L.A_RECENTRE] / c,
        }
        print(f"{mode:8s} box {box:4g} L  N = {rep.tracked:5d}: {r['collisions_per_second']:9.4g} collisions/s  "
              f"({r['microseconds_per_collision']:.2f} us each; events/collision {r['events_per_collision']:.1f}: "
              f"walls {r['wall_events_per_collision']:.1f}, wake-ups {r['wakeups_per_collision']:.1f}, "
              f"hops {r['hops_per_collision']:.2f})", flush=True)
        return r

    rows = []
    ratios = {}
    for rnd in range(args.rounds):
        for mode in args.modes.split(","):
            mine = [dict(measure(mode, float(b)), round=rnd) for b in args.boxes.split(",")]
            rows += mine
            by_box = {r["box"]: r for r in mine}
            if 10.0 in by_box and 60.0 in by_box:
                ratios.setdefault(mode, []).append(
                    by_box[60.0]["microseconds_per_collision"] / by_box[10.0]["microseconds_per_collision"])
    for mode, rs in ratios.items():
        print(f"{mode}: cost per collision, 60 L / 10 L window: " + ", ".join(f"{r:.2f}" for r in rs))
    if len(args.modes.split(",")) > 1:
        for rnd in range(args.rounds):
            r10 = {r["far_bath"]: r for r in rows if r["round"] == rnd and r["box"] == 10.0}
            if "implicit" in r10 and "explicit" in r10:
                print(f"round {rnd}: 10 L window, implicit / explicit cost per collision: "
                      f"{r10['implicit']['microseconds_per_collision'] / r10['explicit']['microseconds_per_collision']:.2f}")
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    print(f"import {t_import:.2f} s, compile or cache load {t_compile:.2f} s; "
          f"load average {load[0]:.2f} on {os.cpu_count()} cores" if load else "")
    out = {"benchmark": "md", "version": VERSION, "scene": scene.to_dict(), "rows": rows,
           "ratio_60_over_10": ratios, "import_seconds": t_import, "compile_seconds": t_compile,
           "python": sys.version.split()[0], "load_average": load, "cpu_count": os.cpu_count()}
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
