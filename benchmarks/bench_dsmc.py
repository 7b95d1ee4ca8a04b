"""DSMC speed against the C yardstick, measured in the same run at the same scene.

usage: python benchmarks/bench_dsmc.py [--yardstick benchmarks/yardstick/yardstick.c]
           [--collisions 1e7] [--alpha 0.5 --mass-ratio 1 --inertia 1/12 --density 1]
           [--rounds 3] [--workers N] [--out bench_dsmc.json] [--no-cold]

Each round runs the yardstick (benchmarks/yardstick.py: a plain C loop of the same exact DSMC,
cc -O2, single thread), then
needlebath on one worker (one replica) and on all cores (one replica per worker pair), all
at the same scene and collision count; speeds are collisions per wall second with the
compilation excluded. Ratios are taken within a round and the median over rounds is
reported (the machine is shared, so single timings are noisy). The yardstick times itself
with clock(), i.e. CPU time, which a loaded machine does not slow down; the one-worker
ratio is therefore also given per CPU second (like for like). The first-call cost
(compile or cache load in this process) and, unless --no-cold, a cold compilation in a
fresh process with an empty numba cache are reported separately. Runs with the installed
package (``pip install .`` or ``pip install -e .``), from any directory.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path

import yardstick as ys  # benchmarks/yardstick.py, beside this script


def _num(text):
    return float(Fraction(text)) if "/" in text else float(text)


def yardstick(source, scene, collisions):
    out = ys.run(scene.alpha, scene.mass_ratio, scene.inertia, scene.density, collisions, source=source)
    return ys.rate(out), out, ys.gammas(out)


def cold_compile_seconds():
    """First-call cost in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory() as tmp:
        code = ("import time; from needlebath import dsmc; from needlebath.scene import Scene; "
                "t = time.perf_counter(); "
                "r = dsmc.run(Scene(0.5), 1000, replicas=1); print(r.cost.compile_seconds)")
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        return float(out.stdout.split()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description="DSMC speed against the C yardstick")
    ap.add_argument("--yardstick", default=str(ys.SOURCE), help="the yardstick's C source")
    ap.add_argument("--collisions", type=float, default=1e7)
    ap.add_argument("--alpha", type=_num, default=0.5)
    ap.add_argument("--mass-ratio", type=_num, default=1.0)
    ap.add_argument("--inertia", type=_num, default=1 / 12)
    ap.add_argument("--density", type=_num, default=1.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=None)
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-compile measurement")
    args = ap.parse_args(argv)

    from needlebath import dsmc
    from needlebath.scene import Scene

    scene = Scene(args.alpha, args.mass_ratio, args.inertia, args.density)
    n = int(args.collisions)
    t0 = time.perf_counter()
    first = dsmc.run(scene, 1000, replicas=1, seed=0)
    first_call = {"compile_seconds": first.cost.compile_seconds, "wall_seconds": time.perf_counter() - t0}
    rounds = []
    for k in range(args.rounds):
        c_rate, c_out, c_gammas = yardstick(args.yardstick, scene, n)
        one = dsmc.run(scene, n, replicas=1, seed=k, workers=1)
        allc = dsmc.run(scene, n, replicas=args.workers, seed=k, workers=args.workers)
        row = {
            "yardstick_collisions_per_second": c_rate, "yardstick_output": c_out,
            "one_worker_collisions_per_second": one.cost.collisions_per_second,
            "all_cores_collisions_per_second": allc.cost.collisions_per_second,
            "all_cores_wall_seconds": allc.cost.wall_seconds,
            "ratio_one_worker": one.cost.collisions_per_second / c_rate,
            # the yardstick times itself with clock() (CPU time): the like-for-like ratio
            "one_worker_cpu_collisions_per_second": one.cost.collisions / one.cost.cpu_seconds,
            "ratio_one_worker_cpu": one.cost.collisions / one.cost.cpu_seconds / c_rate,
            "ratio_all_cores": allc.cost.collisions_per_second / c_rate,
            "candidates_per_collision": one.cost.candidates / one.cost.collisions,
            "gamma_T": [one.gamma_T.value, allc.gamma_T.value], "yardstick_gammas": c_gammas,
        }
        rounds.append(row)
        print(f"round {k + 1}: yardstick {c_rate / 1e6:.2f} Mcoll/s | needlebath 1 worker "
              f"{row['one_worker_collisions_per_second'] / 1e6:.2f} Mcoll/s (x{row['ratio_one_worker']:.2f}; "
              f"per CPU second x{row['ratio_one_worker_cpu']:.2f}), "
              f"{args.workers} workers {row['all_cores_collisions_per_second'] / 1e6:.2f} Mcoll/s "
              f"(x{row['ratio_all_cores']:.2f}, {n:.3g} collisions in {allc.cost.wall_seconds:.2f} s)", flush=True)
    summary = {
        "scene": scene.to_dict(), "collisions": n, "workers": args.workers, "rounds": rounds,
        "ratio_one_worker_median": statistics.median(r["ratio_one_worker"] for r in rounds),
        "ratio_one_worker_cpu_median": statistics.median(r["ratio_one_worker_cpu"] for r in rounds),
        "ratio_all_cores_median": statistics.median(r["ratio_all_cores"] for r in rounds),
        "first_call": first_call,
        "candidates_per_collision": rounds[0]["candidates_per_collision"],
    }
    if not args.no_cold:
        summary["cold_compile_seconds"] = cold_compile_seconds()
    print(f"median ratio to the C yardstick: 1 worker x{summary['ratio_one_worker_median']:.2f} "
          f"(wall), x{summary['ratio_one_worker_cpu_median']:.2f} (CPU time, as the yardstick's clock()); "
          f"{args.workers} workers x{summary['ratio_all_cores_median']:.2f} (wall)")
    print(f"first call in this process (compile or cache load): {first_call['compile_seconds']:.2f} s"
          + (f"; cold compile, empty cache: {summary['cold_compile_seconds']:.1f} s" if not args.no_cold else ""))
    if args.out:
        Path(args.out).write_text(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
