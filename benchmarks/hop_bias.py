"""Bias of the MD's hop regularisation of inelastic collapse against the exact sliding phase.

    python benchmarks/hop_bias.py [--collisions 1.6e7] [--slide-collisions 4e7]
                                  [--speeds 0.01,0.02,0.04,0.08] [--processes 2]
                                  [--out hop_bias.json]

The bias is a property of the two-body contact model, which the MD shares with the
encounter operator (its dilute limit), so it is measured there: for each scene
(alpha, m/M; I = M L^2 / 12) the encounter operator with ``collapse="slide"`` (exact) and
with ``collapse="hops"`` at each v_c, all at one seed. The bias is hops / slide - 1, its
error bar the two runs' error bars added in quadrature (the runs share part of their
random stream, so that is an upper bound). The slope of the bias in v_c is a weighted
least-squares line through zero (the bias vanishes with v_c). Also the hops per collision
and the CPU seconds per collision (one core per run, shared machine: ratios only).

Resumable: each finished run is appended to ``--out`` (JSON Lines) and skipped next time.

Needs the installed package (``pip install .`` or ``pip install -e .``); runs from any directory.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import pathlib

SCENES = [(0.0, 1.0), (0.02, 1.0), (0.05, 1.0), (0.1, 1.0), (0.2, 1.0), (0.0, 10.0), (0.0, 0.1)]


def _one(job):
    alpha, ratio, vc, collisions, replicas, seed = job
    from needlebath import Scene, dsmc
    scene = Scene(alpha, mass_ratio=ratio, inertia=1 / 12, density=1.0)
    kw = dict(collapse="slide") if vc == 0.0 else dict(collapse="hops", collapse_speed=vc)
    r = dsmc.run(scene, int(collisions), replicas=replicas, seed=seed, workers=1, operator="encounter", **kw)
    return {"alpha": alpha, "mass_ratio": ratio, "collapse_speed": vc, "collisions": int(collisions),
            "replicas": replicas, "seed": seed,
            "gamma_T": [r.gamma_T.value, r.gamma_T.error], "gamma_R": [r.gamma_R.value, r.gamma_R.error],
            "hops_per_collision": r.hops_per_collision.value,
            "cpu_per_collision": r.cost.cpu_seconds / r.cost.collisions}


def _key(row):
    return (row["alpha"], row["mass_ratio"], row["collapse_speed"], row["collisions"], row["seed"])


def summary(rows):
    """Per scene: the exact slide, and per v_c the bias in % with its error bar; the slope."""
    by_scene = {}
    for r in rows:
        by_scene.setdefault((r["alpha"], r["mass_ratio"]), []).append(r)
    lines = []
    for (alpha, ratio), rs in sorted(by_scene.items()):
        slide = [r for r in rs if r["collapse_speed"] == 0.0]
        if not slide:
            continue
        s = max(slide, key=lambda r: r["collisions"])
        lines.append(f"alpha={alpha:g} m/M={ratio:g}  slide: gT {s['gamma_T'][0]:.5f}({s['gamma_T'][1]:.5f}) "
                     f"gR {s['gamma_R'][0]:.5f}({s['gamma_R'][1]:.5f})  cpu/coll {s['cpu_per_collision']:.3g}")
        fit = {"gamma_T": [0.0, 0.0], "gamma_R": [0.0, 0.0]}
        for h in sorted((r for r in rs if r["collapse_speed"] > 0.0), key=lambda r: r["collapse_speed"]):
            parts = []
            for g in ("gamma_T", "gamma_R"):
                b = h[g][0] / s[g][0] - 1.0
                e = math.hypot(h[g][1] / s[g][0], s[g][1] * h[g][0] / s[g][0] ** 2)
                parts.append(f"{g} {h[g][0]:.5f}({h[g][1]:.5f}) bias {100 * b:+.3f}({100 * e:.3f}) %")
                w = 1.0 / e ** 2
                fit[g][0] += w * h["collapse_speed"] * b
                fit[g][1] += w * h["collapse_speed"] ** 2
            lines.append(f"   v_c={h['collapse_speed']:g}: " + "  ".join(parts) +
                         f"  hops/coll {h['hops_per_collision']:.3g}  cpu/coll {h['cpu_per_collision']:.3g}")
        if fit["gamma_T"][1] > 0:
            lines.append("   slope of the bias (% per unit v_c, line through 0): " + "  ".join(
                f"{g} {100 * a / b:+.2f}({100 / math.sqrt(b):.2f})" for g, (a, b) in fit.items()))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collisions", type=float, default=1.6e7, help="hop-run collisions (over replicas)")
    ap.add_argument("--slide-collisions", type=float, default=4e7)
    ap.add_argument("--speeds", type=str, default="0.01,0.02,0.04,0.08")
    ap.add_argument("--scenes", type=str, default=None, help="alpha:m/M,... (default: the built-in list)")
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--out", type=str, default="hop_bias.jsonl")
    ap.add_argument("--summary", action="store_true", help="only print the summary of --out")
    args = ap.parse_args(argv)

    out = pathlib.Path(args.out)
    rows = [json.loads(x) for x in out.read_text().splitlines() if x.strip()] if out.exists() else []
    if not args.summary:
        scenes = SCENES if args.scenes is None else [tuple(float(v) for v in s.split(":"))
                                                     for s in args.scenes.split(",")]
        speeds = [float(v) for v in args.speeds.split(",")]
        done = {_key(r) for r in rows}
        jobs = []
        for alpha, ratio in scenes:
            jobs.append((alpha, ratio, 0.0, int(args.slide_collisions), args.replicas, args.seed))
            jobs += [(alpha, ratio, vc, int(args.collisions), args.replicas, args.seed) for vc in speeds]
        jobs = [j for j in jobs if (j[0], j[1], j[2], j[3], j[5]) not in done]
        with multiprocessing.Pool(args.processes) as pool, out.open("a") as f:
            for row in pool.imap_unordered(_one, jobs):
                f.write(json.dumps(row) + "\n")
                f.flush()
                rows.append(row)
                print(f"done alpha={row['alpha']} m/M={row['mass_ratio']} v_c={row['collapse_speed']} "
                      f"(load {os.getloadavg()[0]:.2f})", flush=True)
    print(summary(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
