"""``needlebath atlas``: tabulate the encounter limit on the atlas grid (resumable)."""

from __future__ import annotations

import sys

from needlebath.cli.args import add_quiet_argument, add_seed_argument, add_workers_argument, count


def add_parser(subparsers):
    """Add ``needlebath atlas``: build the atlas of the dilute limit into a directory.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``atlas`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath atlas``.
    """
    from needlebath.validation.atlas import DEFAULT_PASSES, PASS0_COLLISIONS, TARGET

    p = subparsers.add_parser(
        "atlas", help="tabulate the encounter limit (the exact dilute limit) on the atlas grid, resumable",
        description="Run the encounter DSMC at every node of the atlas grid (alpha, m/M, I/(M L^2)): pass 0 at "
                    f"{PASS0_COLLISIONS:.0e} collisions per node, then top-up passes for the nodes whose error bar "
                    f"is above {TARGET:.1%}, then the held-out scenes that measure the interpolation error. "
                    "Writes OUT/points.jsonl (each finished point, as it finishes) and OUT/atlas.json; rerunning "
                    "into the same --out continues where it stopped.")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    add_seed_argument(p, help="root seed (default 0)")
    add_workers_argument(p, 2, "local worker processes (default 2)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of a dask distributed scheduler to run the points on "
                        "(default: none, local processes)")
    p.add_argument("--passes", type=count("passes", 1, 100), default=DEFAULT_PASSES,
                   help=f"passes at most, pass 0 included; 1 runs pass 0 only (default {DEFAULT_PASSES})")
    p.add_argument("--no-held-out", dest="held_out", action="store_false",
                   help="do not run the held-out scenes (no interpolation error is measured)")
    p.add_argument("--density-law", action="store_true",
                   help="instead of the atlas, measure the density law a n (MD at n L^2 = 0.1 and 0.3 against the "
                        "encounter limit) on the builder's needles into OUT/density_law.json, resumable "
                        "(OUT/density_points.jsonl)")
    p.add_argument("--md-collisions", type=count("md-collisions"), default=4 * 10**6,
                   help="with --density-law: collisions of each MD point (default 4e6)")
    p.add_argument("--limit-collisions", type=count("limit-collisions"), default=4 * 10**7,
                   help="with --density-law: collisions of each encounter-limit point (default 4e7)")
    add_quiet_argument(p)
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    """Run ``needlebath atlas`` with its parsed arguments; a summary on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath atlas``.

    Returns
    -------
    int
        The exit status: 0 on success, 1 when a point ends in error.
    """
    from needlebath.cli.progress import Progress
    from needlebath.validation.atlas import build
    if args.density_law:
        return _run_density_law(args)

    log = lambda msg: print(f"needlebath atlas: {msg}", file=sys.stderr)
    with Progress("atlas", unit="pt", quiet=args.quiet) as bar:
        rec = build(args.out, seed=args.seed, workers=args.workers, scheduler=args.scheduler, passes=args.passes,
                    held_out=args.held_out, progress=bar, log=None if args.quiet else log)
    prov = rec["provenance"]
    nodes = sum(b["finished"] for b in prov["passes"][:1])
    held = rec.get("held_out")
    tail = ""
    if held and held["summary"].get("count"):
        s = held["summary"]
        tail = (f"; held-out ({s['count']} scenes): rms z {s['gamma_T']['rms_z']:.2f}, {s['gamma_R']['rms_z']:.2f}, "
                f"excess relative {s['gamma_T']['excess_relative']:.2%}, {s['gamma_R']['excess_relative']:.2%} "
                f"(gamma_T, gamma_R)")
    print(f"wrote {args.out}/atlas.json ({nodes} nodes, {len(prov['above_target'])} above target, "
          f"{len(prov['failed_nodes'])} failed; {prov['cpu_seconds']:.0f} CPU s{tail})")
    for e in prov["errors"]:
        print(f"needlebath atlas: error in {e['point']}: {e['message']}", file=sys.stderr)
    if prov["errors"]:
        print(f"needlebath atlas: {len(prov['errors'])} point(s) ended in an error (a bug, not physics)",
              file=sys.stderr)
        return 1
    return 0


def _run_density_law(args) -> int:
    from needlebath.cli.progress import Progress
    from needlebath.validation.predict import DENSITY_LAW_NEEDLES, build_density_law
    with Progress("density law", unit="pt", quiet=args.quiet) as bar:
        law = build_density_law(args.out, DENSITY_LAW_NEEDLES, md_collisions=args.md_collisions,
                                limit_collisions=args.limit_collisions, seed=args.seed, workers=args.workers,
                                scheduler=args.scheduler, progress=bar)
    print(f"wrote {args.out}/density_law.json ({len(law.entries)} of {len(DENSITY_LAW_NEEDLES)} needles; "
          f"{law.provenance.get('cpu_seconds', 0.0):.0f} CPU s)")
    return 0


def resume_hint(args) -> str:
    """The interrupted-run line's advice (needlebath.cli).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the interrupted ``needlebath atlas``.

    Returns
    -------
    str
        How to resume it.
    """
    return (f"finished points are in {args.out}/points.jsonl and {args.out}/atlas.json holds them; "
            f"run the same command again to compute the rest")
