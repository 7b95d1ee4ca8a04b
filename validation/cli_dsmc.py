"""``needlebath dsmc``: exact DSMC of the needle's Boltzmann equation (parse, call, print)."""

from __future__ import annotations

from needlebath.validation.cli_common import (MAX_WORKERS, add_quiet_argument, add_scene_arguments, count,
                                              number, print_json, scene_from_args)

#: dsmc.run keeps a blocking accumulator per replica: at most 1e4 replicas (dsmc.solver).
MAX_RUN_REPLICAS = 10_000


def add_parser(subparsers):
    p = subparsers.add_parser(
        "dsmc", help="exact DSMC of the homogeneous Boltzmann equation (time averages, error bars)",
        description="Exact DSMC (thinning) of one needle in a Maxwellian point bath: time-averaged "
                    "gamma_T = <M v^2>/(2T), gamma_R = <I omega^2>/T with replica error bars.")
    add_scene_arguments(p)
    p.add_argument("--collisions", type=count("collisions"), default=10**7,
                   help="total collisions over all replicas after burn-in (default 1e7)")
    p.add_argument("--replicas", type=count("replicas", high=MAX_RUN_REPLICAS), default=4,
                   help="independent replicas (default 4; with fewer than 10 the error bar is the larger "
                        "of the replica and the pooled blocking error)")
    p.add_argument("--seed", type=count("seed", low=0, high=2**63 - 1), default=0,
                   help="root seed of numpy.random.SeedSequence (default 0)")
    p.add_argument("--workers", type=count("workers", high=MAX_WORKERS), default=None,
                   help="threads (default: all cores); results do not depend on it")
    p.add_argument("--rate", choices=("exact", "frozen"), default="exact",
                   help="exact thinning (default) or the paper's frozen-rate approximation")
    from needlebath.dsmc import solver  # the help states the solver's own constants
    p.add_argument("--burn-in", type=number, default=None,
                   help="simulated time discarded per replica, in L sqrt(M/T) (default: "
                        f"{solver.BURN_IN_RELAXATION_TIMES:g} slowest relaxation times of the Gaussian "
                        f"theory, at least {solver.MIN_BURN_IN_COLLISIONS} collisions)")
    p.add_argument("--histograms", action="store_true",
                   help="also sample the v.u_perp, v.u and omega distributions")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_quiet_argument(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from needlebath import dsmc
    from needlebath.validation.progress import Progress

    scene = scene_from_args(args)
    with Progress("dsmc", total=args.collisions, unit="coll", quiet=args.quiet) as bar:
        result = dsmc.run(scene, args.collisions, replicas=args.replicas, seed=args.seed,
                          workers=args.workers, rate=args.rate, histograms=args.histograms,
                          progress=bar, burn_in=args.burn_in)
    if args.json:
        print_json(result.to_dict())
        return 0
    _print_text(result)
    return 0


def _fmt(est, digits=5, why="n/a (one replica)"):
    """value +- error with enough digits to show the error's two leading figures."""
    import math

    if not math.isfinite(est.error):
        return f"{est.value:.{digits}f} +- {why}"
    if est.error > 0:
        digits = max(digits, min(15, 1 - math.floor(math.log10(est.error))))
    return f"{est.value:.{digits}f} +- {est.error:.{digits}f}"


def _print_text(r):
    s, c = r.scene, r.cost
    print(f"DSMC ({r.rate} rate) of a needle: alpha = {s.alpha:g}, m/M = {s.mass_ratio:g}, "
          f"I/(ML^2) = {s.inertia:.6g}, n L^2 = {s.density:g}, T = {s.temperature:g}")
    for q, label in (("gamma_T", "<M v^2>/(2T) "), ("gamma_R", "<I omega^2>/T")):
        info = r.error_bars.get(q, {})
        how = (f"  ({info['method']} error, {info['degrees_of_freedom']} dof)" if info else "")
        print(f"  {q} = {label} = {_fmt(getattr(r, q))}{how}")
    print(f"  collision frequency     = {_fmt(r.collision_frequency, 4)} per L sqrt(M/T)")
    for name, a in r.autocorrelation_time.items():
        note = "" if a.converged else "  (run too short for its correlation time: lower bound)"
        print(f"  autocorrelation time of {name}: {a.time:.3g} L sqrt(M/T) = {a.collisions:.3g} collisions, "
              f"{a.independent_samples:.3g} independent samples{note}")
    b = r.burn_in
    print(f"  burn-in per replica: {b['time']:.3g} L sqrt(M/T) ({b['collisions']:.0f} collisions, "
          f"{r.cost_burn_in_collisions:.4g} in all), from gamma = ({b['start'][0]:.4g}, {b['start'][1]:.4g})")
    if r.histograms:
        for name, h in r.histograms.items():
            print(f"  {name:8s}: variance {_fmt(h.variance, 4)}, excess kurtosis {_fmt(h.excess_kurtosis, 3)}")
    for w in r.warnings:
        print(f"  warning: {w}")
    print(f"  {c.collisions:.4g} collisions ({c.candidates / max(c.collisions, 1):.2f} candidates each), "
          f"{r.replicas} replicas, {r.workers} workers: {c.wall_seconds:.2f} s "
          f"({c.collisions_per_second / 1e6:.2f} Mcoll/s; compile {c.compile_seconds:.2f} s), "
          f"seed {r.provenance.seed}, needlebath {r.provenance.version}")
