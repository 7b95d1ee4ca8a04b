"""``needlebath plot``: draw a sweep or points file as error-bar curves (parse, call, save)."""

from __future__ import annotations

from needlebath.cli.args import InputError


def _names(text: str) -> list[str]:
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise InputError(f"no field names in {text!r}")
    return names


def add_parser(subparsers):
    """Add ``needlebath plot``: error-bar curves of a sweep file, points.jsonl or sweep --json output.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``plot`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath plot``.
    """
    p = subparsers.add_parser(
        "plot", help="draw a sweep or points file (sweep --resume, validate's points.jsonl) as curves",
        description="Draw fields of a sweep file (JSON Lines from `sweep --resume`, OUT/points.jsonl from "
                    "`validate`, or the JSON of `sweep --json`) against a scene parameter, with error bars "
                    "(the field q_err), one curve per method, operator or other grid. The x axis is "
                    "logarithmic when its values are spaced geometrically (a start:stop:count:log grid).")
    p.add_argument("file", metavar="SWEEP", help="sweep or points file")
    p.add_argument("--x", default="alpha",
                   help="field on the x axis: alpha (= restitution), mass_ratio, inertia, density, or any "
                        "numeric field (default alpha)")
    p.add_argument("--y", default="gamma_T,gamma_R", help="comma-separated fields to draw (default gamma_T,gamma_R)")
    p.add_argument("--by", default=None,
                   help="comma-separated fields that tell the curves apart, e.g. method,operator (default: "
                        "every grouping field that varies in the file: method, task, scene, options)")
    p.add_argument("--xscale", choices=("auto", "linear", "log"), default="auto",
                   help="x axis scale (default auto: log for a geometric grid)")
    p.add_argument("--out", required=True, metavar="FILE", help="figure file to write")
    p.add_argument("--format", choices=("png", "svg", "pdf"), default=None,
                   help="figure format (default: from the --out suffix, png if it has none)")
    p.add_argument("--title", default=None, help="title of the figure (default: none)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    """Run ``needlebath plot`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath plot``.

    Returns
    -------
    int
        The exit status: 0 on success.
    """
    from pathlib import Path

    from needlebath.validation import plot

    fmt = args.format
    suffix = Path(args.out).suffix.lstrip(".").lower()
    if fmt is None:
        fmt = suffix if suffix in plot.FORMATS else "png"
    elif suffix and suffix in plot.FORMATS and suffix != fmt:
        raise InputError(f"--format {fmt} does not match the suffix of --out {args.out}")
    recs = plot.load_points(args.file)
    ax = plot.curves(recs, args.x, _names(args.y), by=_names(args.by) if args.by else None,
                     xscale=args.xscale, title=args.title)
    path = plot.save(ax, args.out, fmt)
    print(f"wrote {path} ({fmt}, {len(recs)} points)")
    return 0
