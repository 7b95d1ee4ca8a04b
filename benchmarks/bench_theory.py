"""Benchmark of the vectorised theory solver (``theory.solve_grid``).

Times solve_grid on 10,000 restitutions and on 10,000 mass ratios (best of --repeats),
and, in the same run, the scalar ``theory.solve`` loop on a subset, so that the speed-up
is a ratio measured on the same machine at the same time.

    python benchmarks/bench_theory.py [--points 10000] [--repeats 5] [--out FILE]

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

import needlebath
from needlebath import theory
from needlebath import Scene
from needlebath.theory import solve, solve_grid


def best_of(repeats, fn):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--points", type=int, default=10_000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--scalar-points", type=int, default=300, help="points of the scalar solve loop")
    p.add_argument("--out", default=None, help="write the results as JSON to this file")
    args = p.parse_args(argv)
    n = args.points
    cases = {
        "alphas (m/M = 1, I = 1/12)": (np.linspace(0, 1, n), 1.0, 1 / 12),
        "mass ratios 1e-6..1e6 (alpha = 0.5, I = 1/12)": (0.5, np.geomspace(1e-6, 1e6, n), 1 / 12),
        "random scenes (alpha, m/M 1e-6..1e6, I 1e-4..1e3)": None,
    }
    rng = np.random.default_rng(0)
    cases["random scenes (alpha, m/M 1e-6..1e6, I 1e-4..1e3)"] = (
        rng.uniform(0, 1, n), 10 ** rng.uniform(-6, 6, n), 10 ** rng.uniform(-4, 3, n))
    solve_grid(0.5, 1.0, 1 / 12)  # warm up imports
    results = []
    for name, (alpha, m, inertia) in cases.items():
        t = best_of(args.repeats, lambda: solve_grid(alpha, m, inertia))
        al, mm, ii = np.broadcast_arrays(alpha, m, inertia)
        idx = np.linspace(0, n - 1, args.scalar_points).astype(int)
        t_scalar = best_of(1, lambda: [solve(Scene(al[i], mm[i], ii[i])) for i in idx]) / idx.size
        results.append(dict(case=name, points=n, best_seconds=t, seconds_per_point=t / n,
                            scalar_seconds_per_point=t_scalar, speedup_vs_scalar=t_scalar / (t / n)))
        print(f"{name:52s} {n} points: {t * 1e3:8.1f} ms  ({t / n * 1e6:6.2f} us/point; scalar solve "
              f"{t_scalar * 1e6:7.1f} us/point, ratio {t_scalar / (t / n):5.1f}x)")
    record = dict(benchmark="theory.solve_grid", version=needlebath.VERSION, repeats=args.repeats,
                  python=platform.python_version(), numpy=np.__version__, machine=platform.machine(),
                  results=results)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(record, f, indent=2)
            f.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
