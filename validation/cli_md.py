"""``needlebath md``: event-driven MD of the needle in an explicit bath (parsing only)."""

from __future__ import annotations

from needlebath.validation.cli_common import (MAX_REPLICAS, MAX_WORKERS, add_quiet_argument, add_scene_arguments,
                                              count, number, print_json, scene_from_args)

#: Fewest replicas: one replica gets the blocking error bar of its time series (explicit_md.run).
MIN_REPLICAS = 1


def add_parser(subparsers):
    # the defaults the help states are the package's own constants, so that they cannot drift
    from needlebath.explicit_md import plan as md

    p = subparsers.add_parser(
        "md", help="event-driven MD: hard needle among explicit bath points with thermal walls",
        description="Event-driven molecular dynamics of one hard needle among non-interacting "
                    "bath points in a window with thermal walls that follows the needle. "
                    "Prints gamma_T, gamma_R with error bars from independent replicas, and the "
                    "diagnostics that explain departures from the Boltzmann equation.")
    add_scene_arguments(p)
    p.add_argument("--box", type=number, default=None,
                   help=f"side of the bath window in units of L (default {md.DEFAULT_BOX:g}, at least "
                        f"{md.MIN_BOX:g})")
    p.add_argument("--collisions", type=count("collisions"), default=10**6,
                   help="needle collisions after burn-in, total over replicas (default 1e6)")
    p.add_argument("--replicas", type=count("replicas", MIN_REPLICAS, MAX_REPLICAS), default=4,
                   help="independent replicas (default 4; one replica gets a blocking error bar from its "
                        "time series, fewer than 10 the larger of the replica and blocking errors)")
    p.add_argument("--seed", type=count("seed", 0, 2**63 - 1), default=0, help="root seed (default 0)")
    p.add_argument("--workers", type=count("workers", 1, MAX_WORKERS), default=1,
                   help="threads running replicas (default 1; the result does not depend on it)")
    p.add_argument("--walls", choices=("thermal", "specular"), default="thermal",
                   help="thermal (flux-weighted re-emission) or specular walls (default thermal)")
    other = [f for f in md.FAR_BATHS if f != md.DEFAULT_FAR_BATH][0]
    p.add_argument("--far-bath", choices=md.FAR_BATHS, default=None,
                   help="implicit: simulate only the bath points near the needle (cost per collision "
                        "independent of the box; thermal walls only); explicit: every point of the "
                        f"window (default {md.DEFAULT_FAR_BATH} with thermal walls, {other} with specular "
                        "walls)")
    p.add_argument("--collapse-speed", type=number, default=None,
                   help="regularisation speed v_c of inelastic collapse in sqrt(T/M) "
                        f"(default {md.DEFAULT_COLLAPSE_SPEED:g})")
    p.add_argument("--json", action="store_true", help="print one JSON record")
    add_quiet_argument(p)
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from needlebath import explicit_md
    from needlebath.validation.progress import Progress

    scene = scene_from_args(args)
    kwargs = {}
    if args.collapse_speed is not None:
        kwargs["collapse_speed"] = args.collapse_speed
    with Progress("md", total=args.collisions, unit="coll", quiet=args.quiet) as bar:
        result = explicit_md.run(scene, args.collisions, replicas=args.replicas, seed=args.seed,
                                 workers=args.workers, box=args.box, walls=args.walls,
                                 far_bath=args.far_bath, progress=bar, **kwargs)
    if args.json:
        d = result.to_dict()
        d.pop("histograms", None)
        print_json(d)
        return 0
    r = result
    b = r.bath
    lines = [
        f"MD  alpha={scene.restitution:g}  m/M={scene.mass_ratio:g}  I={scene.inertia:.6g}  "
        f"n L^2={scene.density:g}  box={r.box:g} L  walls={r.walls}  far bath={r.far_bath}",
        f"  gamma_T = {r.gamma_T.value:.5f} +- {r.gamma_T.error:.5f}",
        f"  gamma_R = {r.gamma_R.value:.5f} +- {r.gamma_R.error:.5f}",
        f"  normal / axial: {r.gamma_normal.value:.5f} +- {r.gamma_normal.error:.5f} / "
        f"{r.gamma_axial.value:.5f} +- {r.gamma_axial.error:.5f}",
        f"  recollisions {100 * r.recollision_fraction.value:.2f}% +- {100 * r.recollision_fraction.error:.2f}%   "
        f"sustained contact {100 * r.contact_time_fraction.value:.3f}% of the time  "
        f"(v_c = {r.collapse_speed:g}, {r.hops_per_collision.value:.3g} hops per collision)",
    ]
    if b is not None:
        lines.append(f"  bath near the needle (r < {b.radii[1] + 0.5 * (b.radii[1] - b.radii[0]):.2g} L): "
                     f"n/n0 = {b.density[:2].mean():.3f}, T/T0 = {b.temperature[:2].mean():.3f}; "
                     f"at r = {b.radii[-1]:.2g} L: n/n0 = {b.density[-1]:.3f}, T/T0 = {b.temperature[-1]:.3f}")
    lines.append(f"  {r.cost.collisions} collisions in {r.cost.wall_seconds:.1f} s "
                 f"({r.cost.collisions_per_second:.3g}/s, compile {r.cost.compile_seconds:.1f} s), "
                 f"burn-in {r.burn_in} per replica, {r.provenance.parameters and dict(r.provenance.parameters)['replicas']} replicas, "
                 f"seed {r.provenance.seed}, needlebath {r.provenance.version}")
    print("\n".join(lines))
    return 0
