"""The checks of issue 21 on the shipped atlas: predict against independent runs.

1. Held-out coverage: at every held-out scene of the atlas (drawn with its stated seed, run at
   4x its nearest node's collisions when the atlas was built), predict's dilute answer from the
   atlas (``predict(scene, dilute=True, max_cpu=0)``: interpolation + node errors) against the
   held-out run: z = (predict - run) / (predict's stated error (+) the run's error), per gamma;
   the share within 2 and 3, and predict's stated relative error bar.
2. Predict against the MD: at held-out scenes with n L^2 in (0, 0.3], predict at ``--tolerance``
   (whatever source it chooses) against an independent MD run at the scene
   (``--md-collisions``, 16 replicas, its own seed): z as above. The scenes are the held-out
   scenes that lie inside the density law's grid (alpha 0.1-0.9, m/M 0.1-10, within 0.1
   decades of I = 1/12: held-out scenes 1 and 2) and the one nearest it outside (scene 19,
   m/M = 10.59, where the law is not known and predict runs the MD itself).

Run (from a checkout, with the package installed)::

    python benchmarks/predict_checks.py --out checks.json [--atlas PATH] [--density 0.1]
        [--tolerance 0.05] [--md-collisions 4e6] [--seed 2027] [--workers 2] [--md-only | --no-md]

The MD runs are kept in ``checks.json.points.jsonl`` as they finish (a rerun reuses them).

Writes one JSON object (parameters, version, the coverage table, the MD checks with the
predict records, the MD records and their CPU) and prints the two tables.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from needlebath import VERSION, InputError, Scene
from needlebath.validation import atlas as A
from needlebath.validation import predict as P

#: Held-out scenes (indices into ``atlas.HELD_OUT``) of the MD checks (module docstring).
MD_SCENES = (1, 2, 19)


def coverage(atlas) -> dict:
    """predict's dilute atlas answers at the atlas' held-out scenes against their runs."""
    rows = []
    for row in atlas.held_out["scenes"]:
        s = row["scene"]
        scene = Scene(s["alpha"], mass_ratio=s["mass_ratio"], inertia=s["inertia"])
        pr = P.predict(scene, 0.5, dilute=True, max_cpu=0, atlas=atlas)
        out = {"scene": s, "collisions": row["collisions"]}
        for q in ("gamma_T", "gamma_R"):
            est = getattr(pr, q)
            out[q] = {"predict": est.value, "predict_err": est.error, "run": row[q], "run_err": row[q + "_err"],
                      "relative_err": est.error / abs(est.value),
                      "z": (est.value - row[q]) / math.hypot(est.error, row[q + "_err"])}
        rows.append(out)
    summary = {"count": len(rows)}
    for q in ("gamma_T", "gamma_R"):
        z = np.array([r[q]["z"] for r in rows])
        summary[q] = {"within_1": float(np.mean(np.abs(z) <= 1)), "within_2": float(np.mean(np.abs(z) <= 2)),
                      "within_3": float(np.mean(np.abs(z) <= 3)), "max_abs_z": float(np.max(np.abs(z)))}
    both = np.array([max(abs(r["gamma_T"]["z"]), abs(r["gamma_R"]["z"])) for r in rows])
    summary["both_within_2"] = float(np.mean(both <= 2))
    summary["both_within_3"] = float(np.mean(both <= 3))
    inside = [r for r in rows if r["scene"]["alpha"] >= 0.05 and 0.03 <= r["scene"]["mass_ratio"] <= 30]
    summary["core_count"] = len(inside)
    summary["core_max_relative_err"] = max((max(r["gamma_T"]["relative_err"], r["gamma_R"]["relative_err"])
                                            for r in inside), default=math.nan)
    return {"rows": rows, "summary": summary}


def speed(atlas, calls: int = 200, seed: int = 0) -> dict:
    """CPU of one atlas answer of predict once imported and loaded: the median over ``calls``
    calls at random needles of the atlas range, each called alone (dilute, and at n L^2 = 0.05
    with the density law where it answers; tolerance 5 %)."""
    rng = np.random.default_rng(seed)
    scene = lambda: Scene(round(float(rng.uniform(0.1, 0.9)), 4), mass_ratio=float(10 ** rng.uniform(-1, 1)),
                          inertia=1 / 12, density=0.05)
    P.predict(scene(), 0.05, max_cpu=0, atlas=atlas)  # the first call reads the tables and loads the kernels
    out = {}
    for name, dilute in (("dilute", True), ("density_law", False)):
        cpu, sources = [], set()
        for _ in range(calls):
            s = scene()
            t0 = time.process_time()
            try:
                pr = P.predict(s, 0.05, max_cpu=0, atlas=atlas, dilute=dilute)
            except InputError:  # outside the density law: the atlas alone cannot answer
                continue
            cpu.append(time.process_time() - t0)
            sources.add(pr.source)
        out[name] = {"calls": len(cpu), "median_cpu_seconds": float(np.median(cpu)),
                     "max_cpu_seconds": float(np.max(cpu)), "sources": sorted(sources)}
    return out


def md_runs(density, md_collisions, seed, workers, results) -> list:
    """The independent MD runs at the held-out scenes of the MD checks (resumable in ``results``)."""
    from needlebath.validation.executors import run_points
    from needlebath.validation.points import Point
    points = [Point.make("md", Scene(A.HELD_OUT[j].restitution, mass_ratio=A.HELD_OUT[j].mass_ratio,
                                     inertia=A.HELD_OUT[j].inertia, density=density),
                         collisions=int(md_collisions), replicas=16, repeat=0) for j in MD_SCENES]
    return run_points(points, seed + 1, workers=workers, results=results)


def md_checks(atlas, density, tolerance, md_collisions, seed, workers, results) -> list:
    """predict at held-out scenes at density n against an independent MD run there."""
    out = []
    for j, md in zip(MD_SCENES, md_runs(density, md_collisions, seed, workers, results)):
        h = A.HELD_OUT[j]
        scene = Scene(h.restitution, mass_ratio=h.mass_ratio, inertia=h.inertia, density=density)
        t0 = time.process_time()
        pr = P.predict(scene, tolerance, seed=seed, workers=workers, atlas=atlas)
        cpu_predict = time.process_time() - t0
        row = {"held_out": j, "scene": scene.to_dict(), "source": pr.source, "predict": pr.to_dict(),
               "predict_cpu_seconds": pr.cpu_seconds, "predict_process_seconds": cpu_predict,
               "md": {k: md.get(k) for k in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err", "collisions",
                                             "cpu_seconds", "seed")}}
        for q in ("gamma_T", "gamma_R"):
            est = getattr(pr, q)
            row["z_" + q] = (est.value - md[q]) / math.hypot(est.error, md[q + "_err"])
        out.append(row)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="JSON file to write")
    ap.add_argument("--atlas", default=None, help="atlas file (default: the package's)")
    ap.add_argument("--density", type=float, default=0.1, help="n L^2 of the MD checks (default 0.1)")
    ap.add_argument("--tolerance", type=float, default=0.05, help="predict's tolerance there (default 0.05)")
    ap.add_argument("--md-collisions", type=float, default=4e6, help="collisions of each MD run (default 4e6)")
    ap.add_argument("--seed", type=int, default=2027, help="root seed (default 2027)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--no-md", action="store_true", help="the coverage table only")
    ap.add_argument("--md-only", action="store_true", help="only run (or resume) the independent MD runs")
    a = ap.parse_args(argv)
    results = a.out + ".points.jsonl"  # the MD runs, resumable
    if a.md_only:
        md_runs(a.density, a.md_collisions, a.seed, a.workers, results)
        return
    atlas = A.Atlas.load(a.atlas) if a.atlas else P.default_atlas()
    if atlas is None or not atlas.held_out:
        raise SystemExit("predict_checks: no atlas with held-out scenes (give --atlas PATH)")
    cov = coverage(atlas)
    res = {"version": VERSION, "atlas_provenance": {k: atlas.provenance.get(k) for k in ("version", "seed", "command",
                                                                                       "cpu_seconds")},
           "coverage": cov, "parameters": vars(a)}
    print(f"held-out coverage ({cov['summary']['count']} scenes): " + "; ".join(
        f"{q} within 2: {cov['summary'][q]['within_2']:.0%}, within 3: {cov['summary'][q]['within_3']:.0%}, "
        f"max |z| {cov['summary'][q]['max_abs_z']:.2f}" for q in ("gamma_T", "gamma_R")))
    print(f"  stated relative error, alpha >= 0.05 and m/M in [0.03, 30] ({cov['summary']['core_count']} scenes): "
          f"at most {cov['summary']['core_max_relative_err']:.3%}")
    res["speed"] = speed(atlas)
    print("  an atlas answer of predict, median CPU over its calls: " + "; ".join(
        f"{k} {v['median_cpu_seconds'] * 1e3:.2f} ms ({v['calls']} calls)" for k, v in res["speed"].items()))
    if not a.no_md:
        res["md_checks"] = md_checks(atlas, a.density, a.tolerance, a.md_collisions, a.seed, a.workers, results)
        for r in res["md_checks"]:
            p = r["predict"]
            print(f"  held-out {r['held_out']} at n L^2 = {a.density:g}: predict ({r['source']}) gamma_T "
                  f"{p['gamma_T']:.4f}({p['gamma_T_err']:.4f}) gamma_R {p['gamma_R']:.4f}({p['gamma_R_err']:.4f}); "
                  f"MD {r['md']['gamma_T']:.4f}({r['md']['gamma_T_err']:.4f}) {r['md']['gamma_R']:.4f}"
                  f"({r['md']['gamma_R_err']:.4f}); z {r['z_gamma_T']:+.2f} {r['z_gamma_R']:+.2f}")
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump(res, f, indent=1, default=float)
        f.write("\n")


if __name__ == "__main__":
    main()
