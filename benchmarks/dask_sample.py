"""Same seed, same numbers on a dask cluster: a sample of a finished report's points recomputed
on a dask.distributed LocalCluster, through the command line, and compared field by field.

Takes the ``points.jsonl`` of a finished ``needlebath validate`` run (``--local``), draws
``--sample`` of its points (seeded; stratified by rung so that every rung is in the sample),
writes every other record into a new output folder and runs ``needlebath validate`` there with
``--scheduler`` pointing at a LocalCluster of ``--workers`` processes: the run resumes, so
exactly the sampled points are computed, on the cluster, and the report is written from them.
Then each recomputed record is compared with the local one (every field but the timings), and
the two ``results.json`` likewise. Prints a table and writes ``OUT/dask_sample.json``.

    python benchmarks/dask_sample.py --local full_local --out full_dask --budget full [--sample 20]

``--sample 0`` recomputes every point: the whole report run again on the cluster.

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import time
from pathlib import Path

# what may differ between two runs of the same point: the cost of running it
TIMING = {"wall_seconds", "cpu_seconds", "compile_seconds", "collisions_per_second", "timing", "cost",
          "points_seconds", "report_seconds", "total_seconds", "load_average", "warm_up_seconds",
          "compile_seconds_by_method", "cpu_seconds_of_points", "cpu_seconds_by_rung", "scheduler", "workers",
          "generated", "created", "command", "seconds", "host", "platform",
          "error_bar_slope"}  # the work-precision study's fit of error bar against CPU seconds


def differences(x, y, path=""):
    """Paths (outside TIMING) where the JSON values x and y differ."""
    if isinstance(x, dict) and isinstance(y, dict):
        out = []
        for k in sorted(set(x) | set(y)):
            if k in TIMING:
                continue
            if k not in x or k not in y:
                out.append(f"{path}/{k} (only in one)")
            else:
                out += differences(x[k], y[k], f"{path}/{k}")
        return out
    if isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
        return [d for i, (a, b) in enumerate(zip(x, y)) for d in differences(a, b, f"{path}[{i}]")]
    return [] if x == y else [path or "/"]


def rung_of(rec) -> str:
    """The ladder rung of a record: :func:`needlebath.validation.points.rung` of its point."""
    from needlebath.scene import Scene
    from needlebath.validation.points import Point, rung
    k = json.loads(rec["point"])
    return rung(Point.make(k["method"], Scene(**k["scene"]), k["task"], **k["options"]))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--local", required=True, help="output folder of the finished local run")
    p.add_argument("--out", required=True, help="new output folder for the dask run")
    p.add_argument("--budget", choices=("quick", "full"), default="full")
    p.add_argument("--sample", type=int, default=20, help="points to recompute (0: all of them)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0, help="the local run's root seed")
    p.add_argument("--sample-seed", type=int, default=20)
    p.add_argument("--compare-only", action="store_true",
                   help="OUT holds the cluster run already: only compare (the same --sample and --sample-seed)")
    args = p.parse_args(argv)
    from distributed import LocalCluster

    local, out = Path(args.local), Path(args.out)
    lines = [ln for ln in (local / "points.jsonl").read_text().splitlines() if ln.strip()]
    records = [json.loads(ln) for ln in lines]
    strata = {}
    for i, rec in enumerate(records):
        strata.setdefault(rung_of(rec), []).append(i)
    rng = random.Random(args.sample_seed)
    # every rung gets its share of the sample, at least one point
    share = {r: max(1, round(args.sample * len(ix) / len(records))) for r, ix in strata.items()}
    while sum(share.values()) > args.sample:
        share[max(share, key=share.get)] -= 1
    chosen = sorted(i for r, ix in strata.items() for i in rng.sample(ix, min(share[r], len(ix))))
    if args.sample <= 0:  # every point: the whole report again on the cluster
        chosen = list(range(len(records)))
    wall = None
    if not args.compare_only:
        out.mkdir(parents=True, exist_ok=True)
        keep = [ln for i, ln in enumerate(lines) if i not in set(chosen)]
        (out / "points.jsonl").write_text("\n".join(keep) + "\n")
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            t0 = time.perf_counter()
            cmd = [sys.executable, "-m", "needlebath", "validate", f"--{args.budget}", "--out", str(out),
                   "--seed", str(args.seed), "--scheduler", cluster.scheduler_address, "--quiet"]
            status = subprocess.call(cmd)
            wall = time.perf_counter() - t0
        if status:
            print(f"validate on the cluster exited with status {status}")
            return 1
    elif (out / "dask_sample.json").exists():
        wall = json.loads((out / "dask_sample.json").read_text()).get("wall_seconds")
    again = {}
    for ln in (out / "points.jsonl").read_text().splitlines():
        if ln.strip():
            rec = json.loads(ln)
            again[(rec["point"], rec["root_seed"])] = rec
    rows, same = [], 0
    for i in chosen:
        a = records[i]
        b = again.get((a["point"], a["root_seed"]))
        diff = ["(not recomputed)"] if b is None else differences(a, b)
        same += not diff
        rows.append({"rung": rung_of(a), "scene": a["scene"], "gamma_T": a.get("gamma_T"),
                     "cpu_seconds_local": a.get("cpu_seconds"), "cpu_seconds_dask": (b or {}).get("cpu_seconds"),
                     "identical": not diff, "differences": diff[:10]})
        print(f"{rung_of(a):10s} alpha={a['scene']['restitution']:<6g} m/M={a['scene']['mass_ratio']:<8.3g} "
              f"n={a['scene']['density']:<7.3g} gamma_T={a.get('gamma_T')!s:22s} "
              f"{'identical' if not diff else 'DIFFERS: ' + ', '.join(diff[:3])}")
    report = differences(json.loads((local / "results.json").read_text()),
                         json.loads((out / "results.json").read_text()))
    print(f"{same} of {len(chosen)} sampled points identical (every field but the timings); "
          f"results.json: {'identical' if not report else str(len(report)) + ' differing fields, e.g. ' + ', '.join(report[:5])}; "
          f"cluster run {wall or float('nan'):.0f} s wall on {args.workers} dask workers")
    (out / "dask_sample.json").write_text(json.dumps(
        {"local": str(local), "sample": rows, "identical": same, "sampled": len(chosen),
         "results_json_differences": report, "wall_seconds": wall, "workers": args.workers,
         "distributed": __import__("distributed").__version__}, indent=1) + "\n")
    return 0 if same == len(chosen) and not report else 1


if __name__ == "__main__":
    sys.exit(main())
