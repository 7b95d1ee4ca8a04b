"""``needlebath validate``: theory, DSMC and MD side by side, as a report."""

from __future__ import annotations

import os
import sys

from needlebath.cli.args import add_quiet_argument, add_seed_argument, add_workers_argument
from needlebath.limits import MAX_WORKERS


def add_parser(subparsers):
    """Add ``needlebath validate``: the validation report of the ladder of methods.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``validate`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath validate``.
    """
    p = subparsers.add_parser(
        "validate", help="run the validation scenes and write report.html, report.md, results.json and PNGs",
        description="Put the theory, the DSMC and the MD side by side on the paper's scenes (Figs 2-6) and "
                    "beyond (dilute-limit breakdown, relaxation, frozen-rate DSMC, speed against accuracy, "
                    "stability maps). --quick takes a few minutes on a laptop; --full uses 10^7 collisions "
                    "per DSMC point (about 3000 CPU s: half an hour on 2 cores) and runs on a dask cluster "
                    "with --scheduler. "
                    "Rerunning into the same --out resumes from OUT/points.jsonl.")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_const", dest="budget", const="quick",
                      help="small budget (default): under 4 minutes on 2 cores")
    size.add_argument("--full", action="store_const", dest="budget", const="full",
                      help="the paper's 10^7 collisions per DSMC point (26-39 minutes on 2 cores, measured)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    add_seed_argument(p, help="root seed (default 0)")
    add_workers_argument(p, None, "local worker processes (default: number of CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of a dask distributed scheduler to run the points on "
                        "(default: none, local processes)")
    p.add_argument("--fresh", action="store_true", help="ignore OUT/points.jsonl and recompute every point")
    add_quiet_argument(p)
    p.set_defaults(run=run, budget="quick")
    return p


def run(args) -> int:
    """Run ``needlebath validate`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath validate``.

    Returns
    -------
    int
        The exit status: 0 on success, 1 when a point ends in error.
    """
    import contextlib
    from pathlib import Path

    from needlebath.cli.progress import Progress
    from needlebath.validation.budget import budget
    from needlebath.validation.executors import output_lock
    from needlebath.validation.suite import run_validation

    workers = args.workers or max(1, min(os.cpu_count() or 1, MAX_WORKERS))
    log = lambda msg: print(f"needlebath validate: {msg}", file=sys.stderr)
    out = Path(args.out)
    with contextlib.suppress(OSError):  # run_validation names any problem with --out
        out.mkdir(parents=True, exist_ok=True)
    # one writer per --out, for the whole run (points, then the report); the same lock as
    # run_points takes on OUT/points.jsonl
    lock = output_lock(out / "points.jsonl", what=f"--out {out}") if out.is_dir() else contextlib.nullcontext()
    with lock, Progress(f"validate --{args.budget}", unit="pt", quiet=args.quiet) as bar:
        summary = run_validation(budget(args.budget), args.out, seed=args.seed, workers=workers,
                                 scheduler=args.scheduler, progress=bar, log=log, resume=not args.fresh)
    t = summary["timing"]
    agree = sum(1 for v in summary["verdict"] if v["verdict"].startswith("agree"))
    print(f"wrote {args.out}/report.html, report.md, results.json ({t['points']} points, "
          f"{t['total_seconds']:.0f} s; {agree} of {len(summary['verdict'])} scenes agree within "
          f"k = {summary['k']:g})")
    if summary["missing"]:
        methods = sorted({f"{m['method']} ({m['task']})" for m in summary["missing"]})
        print(f"not run: {', '.join(methods)} (see the report)", file=sys.stderr)
    errors = {}
    for study in summary["studies"].values():
        for r in study["points"]:
            if r.get("status") not in ("ok", "failed"):
                errors[r.get("point")] = r
    for r in errors.values():
        s = r.get("scene", {})
        print(f"needlebath validate: error in {r.get('method')} ({r.get('task', 'steady')}) at alpha="
              f"{s.get('restitution')} m/M={s.get('mass_ratio')} I={s.get('inertia'):.4g} n={s.get('density')}: "
              f"{r.get('message')}", file=sys.stderr)
    if errors:
        print(f"needlebath validate: {len(errors)} point(s) ended in an error (a bug, not physics); "
              f"the report marks them", file=sys.stderr)
        return 1
    return 0


def resume_hint(args) -> str:
    """The interrupted-run line's advice (needlebath.cli).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the interrupted ``needlebath validate``.

    Returns
    -------
    str
        How to resume (or rerun) it.
    """
    again = "the same command without --fresh" if args.fresh else "the same command"
    return f"finished points are in {args.out}/points.jsonl; run {again} again to compute the rest"
