"""``needlebath baseline``: record the regression scenes' results for ``needlebath regress``."""

from __future__ import annotations

from needlebath.cli.args import add_quiet_argument, add_seed_argument, add_workers_argument


def add_parser(subparsers):
    """Add ``needlebath baseline``: a regression baseline: points and their values with error bars.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``baseline`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath baseline``.
    """
    p = subparsers.add_parser(
        "baseline", help="run the regression scenes and write their results (for `needlebath regress`)",
        description="Run the quick regression scenes (theory, short DSMC and MD runs; about a minute) and "
                    "write their results, seeds and error bars to FILE.")
    p.add_argument("--quick", action="store_true", default=True,
                   help="the quick regression set (the only set; accepted for clarity)")
    p.add_argument("--out", required=True, metavar="FILE", help="baseline file to write (JSON)")
    add_seed_argument(p, help="root seed (default 0)")
    add_workers_argument(p, 1, "local worker processes (default 1)")
    add_quiet_argument(p)
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    """Run ``needlebath baseline`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath baseline``.

    Returns
    -------
    int
        The exit status: 0 on success.
    """
    import contextlib
    from pathlib import Path

    from needlebath.cli.progress import Progress
    from needlebath.validation.executors import output_lock
    from needlebath.validation.regress import regress_points, write_baseline

    out = Path(args.out)
    # one writer per baseline file (its directory must exist: write_baseline says so otherwise)
    lock = (output_lock(out, what=f"the baseline {out}") if out.resolve().parent.is_dir() and not out.is_dir()
            else contextlib.nullcontext())
    with lock, Progress("baseline", unit="pt", quiet=args.quiet) as bar:
        base = write_baseline(regress_points(), args.out, seed=args.seed, workers=args.workers, progress=bar)
    print(f"wrote {args.out}: {len(base['points'])} points, {base['wall_seconds']:.1f} s")
    return 0


def resume_hint(args) -> str:
    """The interrupted-run line's advice (needlebath.cli).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the interrupted ``needlebath baseline``.

    Returns
    -------
    str
        How to resume (or rerun) it.
    """
    return (f"{args.out} was not written (a baseline is written whole, at the end); "
            "run the same command again")
