"""``needlebath sweep``: one method over the outer product of scene grids."""

from __future__ import annotations

import sys

from needlebath.cli.args import (InputError, add_quiet_argument, add_scene_arguments, add_seed_argument,
                                 add_workers_argument, count)
from needlebath.cli.output import print_json
from needlebath.limits import MAX_REPLICAS


def add_parser(subparsers):
    """Add ``needlebath sweep``: one method over the outer product of grids of scenes.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``sweep`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath sweep``.
    """
    from needlebath.dsmc.solver import OPERATORS, RATES  # the choices are the solver's own

    p = subparsers.add_parser(
        "sweep", help="run one method over a grid of scenes (process pool or dask cluster, resumable)",
        description="Run one method over the outer product of the --alpha, --mass-ratio, --inertia and "
                    "--density grids. A grid is x, x1,x2,... or start:stop:count[:log]. Each point's seed "
                    "is derived from --seed and the point itself, so the numbers do not depend on the "
                    "executor or the number of workers.")
    p.add_argument("--method", choices=("theory", "dsmc", "md"), required=True, help="method to run")
    add_scene_arguments(p, density=True, grids=True)
    p.add_argument("--collisions", type=count("collisions"), default=10**5,
                   help="collisions per point, total over replicas (dsmc, md; default 1e5)")
    p.add_argument("--replicas", type=count("replicas", 1, MAX_REPLICAS), default=4,
                   help="independent replicas per point (error bars; default 4)")
    add_seed_argument(p, help="root seed (default 0)")
    add_workers_argument(p, 1, "local worker processes (default 1: run in this process)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of a dask distributed scheduler (e.g. tcp://host:8786) to run the points on "
                        "(default: none, local processes)")
    p.add_argument("--resume", metavar="FILE", default=None,
                   help="JSON Lines results file: finished points are appended as they complete and "
                        "skipped when the sweep is run again (default: none, nothing is kept)")
    p.add_argument("--rate", default="exact", choices=RATES,
                   help="dsmc collision rate: exact (thinning) or the paper's frozen-rate approximation "
                        "(default exact)")
    p.add_argument("--operator", default=None, choices=OPERATORS,
                   help="dsmc collision operator: contact (the paper's equation) or encounter (its dilute "
                        "limit); dsmc only (default contact)")
    p.add_argument("--walls", default="thermal", choices=("thermal", "specular"), help="md walls (default thermal)")
    p.add_argument("--json", action="store_true", help='print {"points": [...]} as JSON')
    add_quiet_argument(p)
    p.set_defaults(run=run)
    return p


def _fmt(value, err=None):
    if value is None:
        return "-"
    if err:
        return f"{value:.5f} ± {err:.5f}"
    return f"{value:.5f}"


def run(args) -> int:
    """Run ``needlebath sweep`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath sweep``.

    Returns
    -------
    int
        The exit status: 0 on success, 1 when a point ends in error.
    """
    from needlebath.cli.progress import Progress
    from needlebath.validation.executors import run_points
    from needlebath.validation.points import grid_points

    options = {}
    if args.operator is not None and args.method != "dsmc":
        raise InputError(f"--operator is an option of the dsmc, not of --method {args.method}")
    if args.method != "theory":
        if args.collisions < args.replicas:
            raise InputError(f"--collisions ({args.collisions}) must be at least --replicas ({args.replicas})")
        options = dict(collisions=args.collisions, replicas=args.replicas)
        if args.method == "dsmc":
            options["rate"] = args.rate
            options["operator"] = args.operator or "contact"  # the default is left out of the point key
        if args.method == "md":
            options["walls"] = args.walls
    points = grid_points(args.method, alpha=args.alpha, mass_ratio=args.mass_ratio, inertia=args.inertia,
                         density=args.density, **options)
    with Progress(f"sweep {args.method}", unit="pt", quiet=args.quiet) as bar:
        records = run_points(points, args.seed, workers=args.workers, scheduler=args.scheduler,
                             results=args.resume, progress=bar)
    failed = [r for r in records if r.get("status") == "failed"]
    errors = [r for r in records if r.get("status") not in ("ok", "failed")]
    if args.json:
        print_json({"points": records})
    else:
        print(f"{'alpha':>7} {'m/M':>8} {'I':>8} {'nL^2':>8}  {'gamma_T':>20}  {'gamma_R':>20}  status")
        for r in records:
            s = r["scene"]
            print(f"{s['restitution']:7.4g} {s['mass_ratio']:8.4g} {s['inertia']:8.4g} {s['density']:8.4g}  "
                  f"{_fmt(r.get('gamma_T'), r.get('gamma_T_err')):>20}  "
                  f"{_fmt(r.get('gamma_R'), r.get('gamma_R_err')):>20}  {r.get('status')}")
    # a physical failure (stall, collapse, no root, slow) is data; an error is a bug: exit 1
    for r in failed + errors:
        s = r["scene"]
        what = "failed" if r in failed else "error"
        print(f"needlebath sweep: point alpha={s['restitution']:g} m/M={s['mass_ratio']:g} "
              f"I={s['inertia']:g} n={s['density']:g} {what} ({r.get('failure')}): {r.get('message')}",
              file=sys.stderr)
    if errors:
        print(f"needlebath sweep: {len(errors)} point(s) ended in an error (a bug, not physics)", file=sys.stderr)
    return 1 if errors else 0


def resume_hint(args) -> str:
    """The interrupted-run line's advice (needlebath.cli).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the interrupted ``needlebath sweep``.

    Returns
    -------
    str
        How to resume (or rerun) it.
    """
    if args.resume:
        return f"finished points are in {args.resume}; run the same command again to compute the rest"
    return "no results were kept (give --resume FILE to keep finished points)"
