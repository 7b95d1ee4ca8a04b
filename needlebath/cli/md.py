"""``needlebath md``: event-driven MD of the needle in an explicit bath (parse, call, print)."""

from __future__ import annotations

from needlebath.cli.args import (InputError, add_quiet_argument, add_relax_arguments, add_scene_arguments,
                                 add_seed_argument, add_workers_argument, count, number, refuse_relax_options,
                                 scene_from_args)
from needlebath.cli.output import print_json, scene_text
from needlebath.limits import MAX_REPLICAS

#: Fewest replicas: one replica gets the blocking error bar of its time series (explicit_md.run).
MIN_REPLICAS = 1


def add_parser(subparsers):
    # the defaults the help states are the package's own constants, so that they cannot drift
    """Add ``needlebath md``: an event-driven MD run in an explicit bath, or its ensemble relaxation.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``md`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath md``.
    """
    from needlebath.cli.relaxation import replicas_default
    from needlebath._contact import COLLAPSE_SPEED_RULE
    from needlebath.explicit_md import plan as md
    from needlebath.explicit_md import relax

    p = subparsers.add_parser(
        "md", help="event-driven MD: hard needle among explicit bath points with thermal walls",
        description="Event-driven molecular dynamics of one hard needle among non-interacting "
                    "bath points in a window with thermal walls that follows the needle. "
                    "Prints gamma_T, gamma_R with error bars from independent replicas, and the "
                    "diagnostics that explain departures from the Boltzmann equation; with --relax the "
                    "ensemble's relaxation gamma_T(t), gamma_R(t) from an initial state in an "
                    "equilibrium bath (time in units of L sqrt(M/T)).")
    add_scene_arguments(p)
    p.add_argument("--box", type=number, default=None,
                   help=f"side of the bath window in units of L (default {md.DEFAULT_BOX:g}, at least "
                        f"{md.MIN_BOX:g})")
    p.add_argument("--collisions", type=count("collisions"), default=10**6,
                   help="needle collisions after burn-in, total over replicas (default 1e6; not with --relax)")
    p.add_argument("--replicas", type=count("replicas", MIN_REPLICAS, MAX_REPLICAS), default=None,
                   help="independent replicas (default 4; one replica gets a blocking error bar from its "
                        "time series, fewer than 10 the larger of the replica and blocking errors; with "
                        f"--relax the ensemble, default {replicas_default(relax)}, at least 2)")
    add_seed_argument(p, help="root seed (default 0)")
    add_workers_argument(p, 1, "threads running replicas (default 1; the result does not depend on it)")
    p.add_argument("--walls", choices=("thermal", "specular"), default="thermal",
                   help="thermal (flux-weighted re-emission) or specular walls (default thermal)")
    other = [f for f in md.FAR_BATHS if f != md.DEFAULT_FAR_BATH][0]
    p.add_argument("--far-bath", choices=md.FAR_BATHS, default=None,
                   help="implicit: simulate only the bath points near the needle (cost per collision "
                        "independent of the box; thermal walls only); explicit: every point of the "
                        f"window (default {md.DEFAULT_FAR_BATH} with thermal walls, {other} with specular "
                        "walls)")
    p.add_argument("--no-returns", dest="returns", action="store_false",
                   help="the overlap-only MD (implicit far bath only): every bath point is forgotten as "
                        "soon as it leaves the needle's disk and fresh entries are not checked against "
                        "the needle's past, so every arrival is a fresh equilibrium one while encounters "
                        "may overlap (default: the MD, in which points that touched the needle are "
                        "followed and may return)")
    p.add_argument("--collapse-speed", type=number, default=None,
                   help="regularisation speed v_c of inelastic collapse in sqrt(T/M) "
                        f"(default {COLLAPSE_SPEED_RULE}; the value used is recorded)")
    p.add_argument("--burn-in-collisions", type=count("burn-in-collisions", low=0), default=None,
                   help="collisions discarded per replica (default: enough for the needle's energy to relax "
                        "and the window's bath to be renewed; not with --relax)")
    p.add_argument("--burn-in-time", type=number, default=None,
                   help="or: simulated time discarded per replica, in L sqrt(M/T) (default: none, the burn-in is "
                        "counted in collisions; not with --relax)")
    add_relax_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON record")
    add_quiet_argument(p)
    p.set_defaults(run=run)
    return p


def _bath_options(args) -> dict:
    """The options of explicit_md.run and explicit_md.relax alike (None: the package's default)."""
    kwargs = dict(seed=args.seed, workers=args.workers, box=args.box, walls=args.walls, far_bath=args.far_bath,
                  returns=args.returns)
    if args.collapse_speed is not None:
        kwargs["collapse_speed"] = args.collapse_speed
    if args.replicas is not None:
        kwargs["replicas"] = args.replicas
    return kwargs


def run(args) -> int:
    """Run ``needlebath md`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath md``.

    Returns
    -------
    int
        The exit status: 0 on success.
    """
    from needlebath import explicit_md
    from needlebath.cli.progress import Progress

    scene = scene_from_args(args)
    if args.relax:
        return _run_relax(args, scene)
    refuse_relax_options(args)
    kwargs = _bath_options(args)
    kwargs.setdefault("replicas", 4)
    with Progress("md", total=args.collisions, unit="coll", quiet=args.quiet) as bar:
        result = explicit_md.run(scene, args.collisions, progress=bar, burn_in_time=args.burn_in_time,
                                 burn_in_collisions=args.burn_in_collisions, **kwargs)
    if args.json:
        d = result.to_dict()
        d.pop("histograms", None)
        print_json(d)
        return 0
    r = result
    b = r.bath
    lines = [
        f"MD  alpha={scene.restitution:g}  m/M={scene.mass_ratio:g}  I={scene.inertia:.6g}  "
        f"n L^2={scene.density:g}  box={r.box:g} L  walls={r.walls}  far bath={r.far_bath}"
        + ("" if r.returns else "  overlap-only (no returns)"),
        f"  gamma_T = {r.gamma_T.value:.5f} +- {r.gamma_T.error:.5f}",
        f"  gamma_R = {r.gamma_R.value:.5f} +- {r.gamma_R.error:.5f}",
        f"  normal / axial: {r.gamma_normal.value:.5f} +- {r.gamma_normal.error:.5f} / "
        f"{r.gamma_axial.value:.5f} +- {r.gamma_axial.error:.5f}",
        f"  collision frequency {_pm(r.collision_frequency)} per L sqrt(M/T)",
        f"  recollisions {100 * r.recollision_fraction.value:.2f}% +- {100 * r.recollision_fraction.error:.2f}%   "
        f"sustained contact {100 * r.contact_time_fraction.value:.3f}% of the time  "
        f"(v_c = {r.collapse_speed:g}, {r.hops_per_collision.value:.3g} hops per collision)",
        f"  arrivals into the needle's disk / equilibrium flux at its velocity: flux {_pm(r.arrival_flux)}, "
        f"temperature {_pm(r.arrival_temperature)} (fresh {_pm(r.arrival_temperature_fresh)}, returning "
        f"{_pm(r.arrival_temperature_returning)})",
        f"  entries returning {100 * r.returning_fraction.value:.2f}% +- {100 * r.returning_fraction.error:.2f}%   "
        f"encounters overlapped {100 * r.overlap_fraction.value:.2f}% +- {100 * r.overlap_fraction.error:.2f}%",
    ]
    if b is not None:
        lines.append(f"  bath near the needle (r < {b.radii[1] + 0.5 * (b.radii[1] - b.radii[0]):.2g} L): "
                     f"n/n0 = {b.density[:2].mean():.3f}, T/T0 = {b.temperature[:2].mean():.3f}; "
                     f"at r = {b.radii[-1]:.2g} L: n/n0 = {b.density[-1]:.3f}, T/T0 = {b.temperature[-1]:.3f}")
    lines.append(f"  {r.cost.collisions} collisions in {r.cost.wall_seconds:.1f} s "
                 f"({r.cost.collisions_per_second:.3g}/s, compile {r.cost.compile_seconds:.1f} s), "
                 f"burn-in {r.burn_in_collisions:.0f} collisions ({r.burn_in_time:.3g} L sqrt(M/T)) per replica, "
                 f"{dict(r.provenance.parameters)['replicas']} replicas, "
                 f"seed {r.provenance.seed}, needlebath {r.provenance.version}")
    print("\n".join(lines))
    return 0


def _pm(e) -> str:
    return f"{e.value:.4f} +- {e.error:.4f}"


def _run_relax(args, scene) -> int:
    from needlebath import explicit_md
    from needlebath.cli import relaxation
    from needlebath.cli.progress import Progress

    for flag, given in (("--burn-in-time", args.burn_in_time is not None),
                        ("--burn-in-collisions", args.burn_in_collisions is not None)):
        if given:
            raise InputError(f"{flag} does not apply with --relax (the ensemble starts from --gamma-T0, --gamma-R0)")
    g_T0, g_R0 = relaxation.initial_state(args)
    times, _ = relaxation.time_grid(args, scene, g_T0, g_R0)
    with Progress("md --relax", unit="replicas", quiet=args.quiet) as bar:
        rel = explicit_md.relax(scene, g_T0, g_R0, times, progress=bar, **_bath_options(args))
    if args.json:
        print_json(rel.to_dict())
        return 0
    c, p = rel.cost, dict(rel.provenance.parameters)
    print(f"relaxation of the MD (box {p.get('box'):g} L, {p.get('walls')} walls, far bath {p.get('far_bath')}, "
          f"v_c = {p.get('collapse_speed'):g}) of a needle: {scene_text(scene)}")
    print(f"from gamma_T0 = {g_T0:g}, gamma_R0 = {g_R0:g} in an equilibrium bath; {rel.replicas} replicas, "
          f"{c.collisions:.4g} collisions, {c.wall_seconds:.2f} s, seed {rel.provenance.seed}; time in units of "
          f"L sqrt(M/T), error bars: one standard error of the ensemble mean")
    relaxation.print_table(rel)
    return 0
