"""``needlebath dsmc``: exact DSMC of the needle's Boltzmann equation (parse, call, print)."""

from __future__ import annotations

from needlebath.cli.args import (InputError, add_quiet_argument, add_relax_arguments, add_scene_arguments,
                                 add_seed_argument, add_workers_argument, count, number, refuse_relax_options,
                                 scene_from_args)
from needlebath.cli.output import print_json, scene_text, value_error


def add_parser(subparsers):
    """Add ``needlebath dsmc``: a DSMC run (contact or encounter operator), or its ensemble relaxation.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``dsmc`` is added.
    """
    from needlebath.cli.relaxation import replicas_default
    # the help states the solver's own constants, so that they cannot drift
    from needlebath._contact import COLLAPSE_SPEED_RULE, DEFAULT_SNAP_SPEED
    from needlebath.dsmc import encounter, plan, relax, solver
    from needlebath.limits import MAX_REPLICAS

    p = subparsers.add_parser(
        "dsmc", help="exact DSMC of the kinetic equation, contact (the paper's) or encounter (its dilute limit) operator",
        description="Exact DSMC (thinning) of one needle in a Maxwellian point bath: time-averaged "
                    "gamma_T = <M v^2>/(2T), gamma_R = <I omega^2>/T with replica error bars, or with --relax "
                    "the ensemble's relaxation gamma_T(t), gamma_R(t) from an initial state (time in units of "
                    "L sqrt(M/T)).")
    add_scene_arguments(p)
    p.add_argument("--collisions", type=count("collisions"), default=10**7,
                   help="total collisions over all replicas after burn-in (default 1e7; not with --relax)")
    p.add_argument("--replicas", type=count("replicas", high=MAX_REPLICAS), default=None,
                   help=f"independent replicas (default 4, at most {solver.MAX_RUN_REPLICAS}; with fewer than 10 "
                        "the error bar is the larger of the replica and the pooled blocking error; with --relax "
                        f"the ensemble, default {replicas_default(relax)})")
    add_seed_argument(p)
    add_workers_argument(p, None, "threads (default: all cores); results do not depend on it")
    p.add_argument("--rate", choices=solver.RATES, default="exact",
                   help="exact: thinning of the exact rate; frozen: the paper's frozen-rate approximation "
                        "(default exact)")
    p.add_argument("--operator", choices=solver.OPERATORS, default="contact",
                   help="collision operator: contact (default; the paper's Boltzmann equation, one contact "
                        "per collision) or encounter (its exact dilute limit: every contact of the two-body "
                        "encounter with a point entering the needle's disk)")
    p.add_argument("--collapse", choices=tuple(encounter.COLLAPSE_MODELS), default=None,
                   help="encounter operator: how a sustained contact is followed: slide (the exact sliding "
                        "phase) or hops (the MD's regularisation, elastic hops at v_c) (default slide, or hops "
                        "when --collapse-speed is given)")
    p.add_argument("--collapse-speed", type=number, default=None,
                   help="encounter operator, --collapse hops: v_c of the hop regularisation in sqrt(T/M) (default "
                        f"{COLLAPSE_SPEED_RULE}, the MD's)")
    p.add_argument("--snap-speed", type=number, default=None,
                   help="encounter operator, --collapse slide: v_s in sqrt(T/M), below which a bounce is snapped "
                        f"to a slide (default {DEFAULT_SNAP_SPEED:g})")
    p.add_argument("--contact-budget", type=count("contact-budget", high=solver.MAX_CONTACT_BUDGET),
                   default=None, help="encounter operator: contacts allowed per encounter (default "
                                      f"{encounter.DEFAULT_CONTACT_BUDGET:g}; capped encounters are counted)")
    p.add_argument("--burn-in-time", type=number, default=None,
                   help="simulated time discarded per replica, in L sqrt(M/T) (default: "
                        f"{plan.BURN_IN_RELAXATION_TIMES:g} slowest relaxation times of the Gaussian "
                        f"theory, at least {plan.MIN_BURN_IN_COLLISIONS} collisions; not with --relax)")
    p.add_argument("--burn-in-collisions", type=count("burn-in-collisions", low=0), default=None,
                   help="or: collisions discarded per replica (default: the burn-in time above; not with --relax)")
    p.add_argument("--histograms", action="store_true",
                   help="also sample the v.u_perp, v.u and omega distributions (not with --relax)")
    add_relax_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_quiet_argument(p)
    p.set_defaults(run=run)


def run(args) -> int:
    """Run ``needlebath dsmc`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath dsmc``.

    Returns
    -------
    int
        The exit status: 0 on success.
    """
    from needlebath import dsmc
    from needlebath.cli.progress import Progress

    scene = scene_from_args(args)
    encounter = dict(operator=args.operator, collapse=args.collapse, collapse_speed=args.collapse_speed,
                     snap_speed=args.snap_speed, contact_budget=args.contact_budget)
    if args.relax:
        return _run_relax(args, scene, encounter)
    refuse_relax_options(args)
    replicas = 4 if args.replicas is None else args.replicas
    with Progress("dsmc", total=args.collisions, unit="coll", quiet=args.quiet) as bar:
        result = dsmc.run(scene, args.collisions, replicas=replicas, seed=args.seed,
                          workers=args.workers, rate=args.rate, histograms=args.histograms,
                          progress=bar, burn_in_time=args.burn_in_time,
                          burn_in_collisions=args.burn_in_collisions, **encounter)
    if args.json:
        print_json(result.to_dict())
        return 0
    _print_text(result)
    return 0


def _run_relax(args, scene, encounter) -> int:
    from needlebath import dsmc
    from needlebath.cli import relaxation

    for flag, given in (("--burn-in-time", args.burn_in_time is not None),
                        ("--burn-in-collisions", args.burn_in_collisions is not None),
                        ("--histograms", args.histograms)):
        if given:
            raise InputError(f"{flag} does not apply with --relax (the ensemble starts from --gamma-T0, --gamma-R0)")
    g_T0, g_R0 = relaxation.initial_state(args)
    times, _ = relaxation.time_grid(args, scene, g_T0, g_R0)
    kwargs = {} if args.replicas is None else {"replicas": args.replicas}
    rel = dsmc.relax(scene, g_T0, g_R0, times, seed=args.seed, workers=args.workers, rate=args.rate,
                     **encounter, **kwargs)
    if args.json:
        print_json(rel.to_dict())
        return 0
    c = rel.cost
    print(f"relaxation of the DSMC ({rel.operator} operator, {rel.rate} rate) of a needle: {scene_text(scene)}")
    print(f"from gamma_T0 = {g_T0:g}, gamma_R0 = {g_R0:g}; {rel.replicas} replicas, {c.collisions:.4g} collisions, "
          f"{c.wall_seconds:.2f} s, seed {rel.provenance.seed}; time in units of L sqrt(M/T), error bars: "
          f"one standard error of the ensemble mean")
    relaxation.print_table(rel)
    return 0


def _print_text(r):
    s, c = r.scene, r.cost
    op = getattr(r, "operator", "contact")
    print(f"DSMC ({op} operator, {r.rate} rate) of a needle: alpha = {s.alpha:g}, m/M = {s.mass_ratio:g}, "
          f"I/(ML^2) = {s.inertia:.6g}, n L^2 = {s.density:g}, T = {s.temperature:g}")
    for q, label in (("gamma_T", "<M v^2>/(2T) "), ("gamma_R", "<I omega^2>/T")):
        info = r.error_bars.get(q, {})
        how = (f"  ({info['method']} error, {info['degrees_of_freedom']} dof)" if info else "")
        print(f"  {q} = {label} = {value_error(getattr(r, q))}{how}")
    print(f"  collision frequency     = {value_error(r.collision_frequency, 4)} per L sqrt(M/T)")
    for name, a in r.autocorrelation_time.items():
        note = "" if a.converged else "  (run too short for its correlation time: lower bound)"
        print(f"  autocorrelation time of {name}: {a.time:.3g} L sqrt(M/T) = {a.collisions:.3g} collisions, "
              f"{a.independent_samples:.3g} independent samples{note}")
    b = r.burn_in_plan
    print(f"  burn-in per replica: {r.burn_in_time:.3g} L sqrt(M/T), {r.burn_in_collisions:.0f} collisions "
          f"({b['rule']}), from gamma = ({b['start'][0]:.4g}, {b['start'][1]:.4g})")
    if op == "encounter":
        model = (f"exact sliding phase, v_s = {r.snap_speed:g}" if r.collapse == "slide"
                 else f"hops, v_c = {r.collapse_speed:g}")
        print(f"  encounter operator (dilute limit), {model} sqrt(T/M), "
              f"contact budget {r.contact_budget}: {r.entries:.4g} entries into the disk")
        for name, label, unit in (("contacts_per_encounter", "contacts per encounter (with a contact)", ""),
                                  ("recollision_fraction", "recollision fraction", ""),
                                  ("hops_per_collision", "hops per collision", ""),
                                  ("miss_fraction", "miss fraction (entries with no contact)", ""),
                                  ("encounter_time", "encounter time", " L sqrt(M/T)"),
                                  ("overlap_density", "overlap density n L^2", "")):
            print(f"  {label:40s} = {value_error(getattr(r, name), 4)}{unit}")
        print(f"  capped encounters                        = {r.capped_encounters}")
    if r.histograms:
        for name, h in r.histograms.items():
            print(f"  {name:8s}: variance {value_error(h.variance, 4)}, excess kurtosis "
                  f"{value_error(h.excess_kurtosis, 3)}")
    for w in r.warnings:
        print(f"  warning: {w}")
    print(f"  {c.collisions:.4g} collisions in {c.encounters:.4g} encounters ({c.events / max(c.collisions, 1):.2f} "
          f"events each), "
          f"{r.replicas} replicas, {r.workers} workers: {c.wall_seconds:.2f} s "
          f"({c.collisions_per_second / 1e6:.2f} Mcoll/s; compile {c.compile_seconds:.2f} s), "
          f"seed {r.provenance.seed}, needlebath {r.provenance.version}")
