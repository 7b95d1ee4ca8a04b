"""``needlebath regress``: re-run a baseline and fail when a result moved beyond its error bars."""

from __future__ import annotations

import sys
from pathlib import Path

from needlebath.cli.args import InputError, add_workers_argument, number


def add_parser(subparsers):
    """Add ``needlebath regress``: a re-run of a baseline's points, compared within --sigma error bars.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``regress`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath regress``.
    """
    p = subparsers.add_parser(
        "regress", help="re-run a baseline with its seeds; exit 1 if a result moved beyond --sigma error bars",
        description="Re-run every point of a baseline written by `needlebath baseline` with the same seeds and "
                    "compare. Exit status 0 when no quantity moved by more than --sigma combined error bars, "
                    "1 (with a table) when one did, 2 for bad input.")
    p.add_argument("--baseline", required=True, metavar="FILE", help="baseline file")
    p.add_argument("--sigma", type=number, default=4.0,
                   help="threshold in combined error bars (default 4)")
    p.add_argument("--junit", metavar="FILE", default=None, help="also write JUnit XML for CI systems (default: none)")
    p.add_argument("--verbose", action="store_true", help="print every quantity, not only those that moved")
    add_workers_argument(p, 1, "local worker processes (default 1)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    """Run ``needlebath regress`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath regress``.

    Returns
    -------
    int
        The exit status: 0 when nothing moved beyond --sigma, 1 otherwise (or when a point ends in error).
    """
    from needlebath.cli.progress import Progress
    from needlebath.validation.regress import format_table, junit_xml, regress

    if args.junit and not Path(args.junit).resolve().parent.is_dir():
        raise InputError(f"--junit: directory {Path(args.junit).parent} does not exist")
    with Progress("regress") as bar:
        passed, rows, info = regress(args.baseline, sigma=args.sigma, workers=args.workers, progress=bar)
    if args.junit:
        try:
            Path(args.junit).write_text(junit_xml(rows, info))
        except OSError as exc:
            raise InputError(f"cannot write --junit {args.junit}: {exc.strerror or exc}") from None
    table = format_table(rows, args.sigma, failures_only=not args.verbose)
    if passed:
        if args.verbose:
            print("\n".join(table.splitlines()[:-1]))
        print(table.splitlines()[-1] + f" ({info['points']} points, {info['wall_seconds']:.1f} s): ok")
        return 0
    print(table)
    print(f"needlebath regress: {sum(not r['passed'] for r in rows)} regression(s)", file=sys.stderr)
    return 1
