"""``needlebath predict``: gamma_T, gamma_R at a tolerance, from the cheapest rung good enough."""

from __future__ import annotations

import sys

from needlebath.cli.args import add_quiet_argument, add_seed_argument, add_workers_argument, grid, number
from needlebath.cli.output import print_json, scene_text, value_error
from needlebath.scene import InputError


def _tolerance(text: str) -> float:
    import argparse

    from needlebath.validation.predict import parse_tolerance
    try:
        return parse_tolerance(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


_tolerance.__name__ = "tolerance"


def add_parser(subparsers):
    """Add ``needlebath predict``: the temperatures at a stated tolerance, choosing the source.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``predict`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath predict``.
    """
    p = subparsers.add_parser(
        "predict", help="gamma_T, gamma_R within a tolerance, from the atlas, an encounter DSMC or the MD",
        description="gamma_T, gamma_R of a scene with a total error bar within --tolerance (relative, both "
                    "gammas), from the cheapest source good enough: the atlas of the dilute limit plus the "
                    "density law a n, an encounter DSMC sized to the tolerance plus the density law, or the MD "
                    "at the scene sized to the tolerance. Prints the error budget (interpolation, statistical, "
                    "density), the CPU spent, what the next tighter tolerance would cost, and how far the "
                    "paper's equation is from the answer. Grids (x1,x2,... or start:stop:count[:log]) give "
                    "their outer product.")
    p.add_argument("--alpha", type=grid, default=grid("0.5"), help="normal restitution in [0, 1] (default 0.5)")
    p.add_argument("--mass-ratio", type=grid, default=grid("1"), help="bath point mass over needle mass m/M (default 1)")
    p.add_argument("--inertia", type=grid, default=grid("1/12"), help="moment of inertia I/(M L^2) (default 1/12)")
    p.add_argument("--density", type=grid, default=None, help="bath density n L^2 (default 0.1)")
    p.add_argument("--dilute", action="store_true",
                   help="answer the dilute limit n -> 0 (the atlas or an encounter DSMC; no density correction, "
                        "no MD); not with --density")
    p.add_argument("--tolerance", type=_tolerance, default=0.01,
                   help="relative tolerance on both gammas, 1 sigma, as 0.01 or 1%% (default 0.01)")
    p.add_argument("--max-cpu", type=number, default=None, metavar="S",
                   help="CPU seconds a run may spend at most; 0 forbids runs (default: no cap)")
    p.add_argument("--plan", action="store_true", help="print the choice and its CPU estimate, run nothing")
    p.add_argument("--atlas", default=None, metavar="PATH",
                   help="atlas file (atlas.json of `needlebath atlas`; default: the package's, when it ships one)")
    p.add_argument("--density-law", default=None, metavar="PATH",
                   help="density-law file (default: the package's validation/density_law.json)")
    p.add_argument("--json", action="store_true",
                   help='print JSON: one object for one scene, {"points": [...]} for a grid')
    add_seed_argument(p)
    add_workers_argument(p, 1, "local worker processes for a run (default 1; the answer does not depend on it)")
    add_quiet_argument(p)
    p.set_defaults(run=run)
    return p


def _scenes(args):
    from needlebath.cli.args import scene_grid
    if args.density is None:
        args.density = grid("0.1")
    elif args.dilute:
        raise InputError("give --density or --dilute (the limit n -> 0), not both")
    axes = (args.alpha, args.mass_ratio, args.inertia, args.density)
    return scene_grid(args), any(len(v) > 1 for v in axes)


def _budget_line(pr, q):
    b = pr.error_budget
    return ", ".join(f"{part} {b[part][q]:.2g}" for part in ("interpolation", "statistical", "density"))


def _print_one(pr):
    import math
    if pr.source is None:
        print("no source can answer")
        return
    where = scene_text(pr.scene)
    if pr.dilute:
        where = where.rsplit(", n L^2", 1)[0] + ", n L^2 -> 0 (the dilute limit)"
    print(f"predict at tolerance {pr.tolerance:.3g}: {where}")
    if not math.isfinite(pr.gamma_T.value):
        print(f"  plan: {pr.source}, about {pr.cpu_estimate:.3g} CPU s")
    else:
        for q in ("gamma_T", "gamma_R"):
            print(f"  {q} = {value_error(getattr(pr, q))}  (budget, 1 sigma: {_budget_line(pr, q)}; "
                  f"density correction a n = {pr.density_correction[q]:+.3g})")
        print(f"  source: {pr.source}; {pr.collisions} collisions, {pr.cpu_seconds:.3g} CPU s "
              f"(planned {pr.cpu_estimate:.3g})")
        d = pr.theory_distance()
        print("  the paper's equation: " + ", ".join(
            f"{q} {getattr(pr, 'theory_' + q):.6g} ({d[q]['percent']:+.2f} %, {d[q]['error_bars']:+.1f} error bars)"
            for q in ("gamma_T", "gamma_R")))
    for r in pr.reasons:
        print(f"  passed over: {r}")
    nxt = f"{pr.next_source}, about {pr.next_cpu_estimate:.3g} CPU s" if pr.next_source else "no source"
    print(f"  next tighter tolerance {pr.next_tolerance:.3g}: {nxt}")
    for w in pr.warnings:
        print(f"  warning: {w}")


def run(args) -> int:
    """Run ``needlebath predict`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath predict``.

    Returns
    -------
    int
        The exit status: 0 on success.
    """
    import math

    from needlebath.validation.predict import default_atlas, predict_many
    if args.max_cpu is not None and args.max_cpu < 0:
        raise InputError(f"--max-cpu must be >= 0, got {args.max_cpu:g}")
    scenes, is_grid = _scenes(args)
    atlas = args.atlas
    if atlas is None:
        atlas = default_atlas()
        if atlas is None:
            if args.max_cpu == 0:
                raise InputError("the package ships no atlas (validation/atlas.json) and runs are forbidden "
                                 "(--max-cpu 0): give --atlas PATH or allow runs")
    results = predict_many(scenes, args.tolerance, max_cpu=args.max_cpu, plan=args.plan, seed=args.seed,
                           workers=args.workers, atlas=False if atlas is None else atlas, density_law=args.density_law,
                           dilute=args.dilute)
    if atlas is None and not args.quiet:
        print("needlebath predict: the package ships no atlas; answered from runs (encounter DSMC or MD)",
              file=sys.stderr)
    if args.json:
        recs = [r.to_dict() for r in results]
        print_json({"points": recs} if is_grid else recs[0])
        return 0
    if not is_grid:
        _print_one(results[0])
        return 0
    print(f"{'alpha':>7} {'m/M':>9} {'I/ML^2':>9} {'nL^2':>7} {'source':>9} {'gamma_T':>22} {'gamma_R':>22} "
          f"{'CPU s':>8}")
    for r in results:
        s = r.scene
        vt = value_error(r.gamma_T) if math.isfinite(r.gamma_T.value) else f"plan {r.cpu_estimate:.3g} s"
        vr = value_error(r.gamma_R) if math.isfinite(r.gamma_R.value) else ""
        n = "0" if r.dilute else f"{s.density:.4g}"
        print(f"{s.restitution:7.4g} {s.mass_ratio:9.4g} {s.inertia:9.4g} {n:>7} {str(r.source):>9} "
              f"{vt:>22} {vr:>22} {r.cpu_seconds:8.3g}")
    return 0
