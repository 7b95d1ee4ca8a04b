"""``needlebath validate``: theory, DSMC and MD side by side, as a report."""

from __future__ import annotations

import os
import sys

from needlebath.validation.cli_common import MAX_WORKERS, count


def add_parser(subparsers):
    p = subparsers.add_parser(
        "validate", help="run the validation scenes and write report.html, report.md, results.json and PNGs",
        description="Put the theory, the DSMC and the MD side by side on the paper's scenes (Figs 2-6) and "
                    "beyond (dilute-limit breakdown, relaxation, frozen-rate DSMC, speed against accuracy, "
                    "stability maps). --quick takes a few minutes on a laptop; --full uses 10^7 collisions "
                    "per DSMC point and is meant for a workstation or a dask cluster (--scheduler). "
                    "Rerunning into the same --out resumes from OUT/points.jsonl.")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_const", dest="budget", const="quick",
                      help="small budget (default): under 4 minutes on 2 cores")
    size.add_argument("--full", action="store_const", dest="budget", const="full",
                      help="the paper's 10^7 collisions per DSMC point (hours on one machine)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    p.add_argument("--seed", type=count("seed", 0, 2**63 - 1), default=0, help="root seed (default 0)")
    p.add_argument("--workers", type=count("workers", 1, MAX_WORKERS), default=None,
                   help="local worker processes (default: number of CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of a dask distributed scheduler to run the points on")
    p.add_argument("--fresh", action="store_true", help="ignore OUT/points.jsonl and recompute every point")
    p.set_defaults(run=run, budget="quick")
    return p


def run(args) -> int:
    from needlebath.validation import scenes
    from needlebath.validation.progress import Progress
    from needlebath.validation.suite import run_validation

    workers = args.workers or max(1, min(os.cpu_count() or 1, MAX_WORKERS))
    log = lambda msg: print(f"needlebath validate: {msg}", file=sys.stderr)
    with Progress(f"validate --{args.budget}") as bar:
        summary = run_validation(scenes.budget(args.budget), args.out, seed=args.seed, workers=workers,
                                 scheduler=args.scheduler, progress=bar, log=log, resume=not args.fresh)
    t = summary["timing"]
    agree = sum(1 for v in summary["verdict"] if v["verdict"].startswith("agree"))
    print(f"wrote {args.out}/report.html, report.md, results.json ({t['points']} points, "
          f"{t['total_seconds']:.0f} s; {agree} of {len(summary['verdict'])} scenes agree within "
          f"k = {summary['k']:g})")
    if summary["missing"]:
        methods = sorted({f"{m['method']} ({m['task']})" for m in summary["missing"]})
        print(f"not run: {', '.join(methods)} (see the report)", file=sys.stderr)
    return 0
