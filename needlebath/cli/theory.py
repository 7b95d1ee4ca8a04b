"""``needlebath theory``: the Gaussian-ansatz theory (eqs 14-17), stationary or relaxing."""

from __future__ import annotations

from needlebath.cli.args import InputError, add_relax_arguments, grid, refuse_relax_options
from needlebath.cli.output import print_json, scene_text

_NOTE = ("gamma_T = <M v^2>/(2T), gamma_R = <I omega^2>/T: needle temperatures over the bath's; "
         "a, b: eqs (16)-(17); k = L^2/(4 I (1/m + 1/M)); nu: mean collision rate per unit "
         "time L sqrt(M/T)")


def add_parser(subparsers):
    """Add ``needlebath theory``: the Gaussian theory's gamma_T, gamma_R, a, b, k (eqs 14-17), or its relaxation.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``needlebath`` parser, to which ``theory`` is added.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``needlebath theory``.
    """
    p = subparsers.add_parser(
        "theory", help="Gaussian-ansatz theory of the needle temperatures (Viot & Talbot eqs 14-17)",
        description="Stationary gamma_T, gamma_R of the Gaussian-ansatz Enskog-Boltzmann theory, on one "
                    "scene or a grid (x, x1,x2,... or start:stop:count[:log] for any of --alpha, "
                    "--mass-ratio, --inertia, --density; several grids give their outer product), or "
                    "with --relax the relaxation curves gamma_T(t), gamma_R(t) from an initial state "
                    "(time in units of L sqrt(M/T)).")
    p.add_argument("--alpha", type=grid, default=grid("0.5"),
                   help="normal restitution coefficient in [0, 1] (default 0.5)")
    p.add_argument("--mass-ratio", type=grid, default=grid("1"),
                   help="bath point mass over needle mass m/M (default 1)")
    p.add_argument("--inertia", type=grid, default=grid("1/12"),
                   help="moment of inertia I/(M L^2), e.g. 1/12 (default 1/12)")
    p.add_argument("--density", type=grid, default=grid("1"),
                   help="bath density n L^2: sets the time scale only (collision rate, --relax; default 1)")
    add_relax_arguments(p)
    p.add_argument("--json", action="store_true",
                   help='print JSON: one object for one scene, {"points": [...]} for a grid')
    p.set_defaults(run=run)
    return p


def _scenes(args):
    from needlebath.cli.args import scene_grid
    return scene_grid(args)


def _results(scenes):
    """TheoryResult per scene, via the vectorised solver (one call for the whole grid)."""
    import time

    import numpy as np

    from needlebath.result import Cost, Provenance
    from needlebath.theory.gaussian import TheoryResult, solve, solve_grid

    if len(scenes) == 1:
        return [solve(scenes[0])]
    t0 = time.perf_counter()
    g = solve_grid(np.array([s.restitution for s in scenes]), np.array([s.mass_ratio for s in scenes]),
                   np.array([s.inertia for s in scenes]), density=np.array([s.density for s in scenes]))
    cost = Cost(wall_seconds=(time.perf_counter() - t0) / len(scenes))
    prov = Provenance.of("theory", None, root_finder="brent")
    return [TheoryResult(s, float(g["gamma_T"][i]), float(g["gamma_R"][i]), float(g["a"][i]),
                         float(g["b"][i]), float(g["k"][i]), cost, prov,
                         float(g["collision_frequency"][i])) for i, s in enumerate(scenes)]


def _run_relax(args, scenes) -> int:
    from needlebath.cli import relaxation
    from needlebath.result import VERSION
    from needlebath.theory import relax, solve

    if len(scenes) != 1:
        raise InputError("--relax takes one scene: give single values of --alpha, --mass-ratio, "
                         "--inertia and --density")
    scene = scenes[0]
    g_T0, g_R0 = relaxation.initial_state(args)
    times, t_max = relaxation.time_grid(args, scene, g_T0, g_R0)
    stationary = solve(scene)
    rel = relax(scene, g_T0, g_R0, times)
    if args.json:
        print_json({"method": "theory", "task": "relax", "scene": scene.to_dict(),
                    "gamma_T0": g_T0, "gamma_R0": g_R0, "t_max": t_max,
                    "times": rel.times, "gamma_T": rel.gamma_T, "gamma_R": rel.gamma_R,
                    "stationary": {"gamma_T": stationary.gamma_T, "gamma_R": stationary.gamma_R},
                    "time_unit": "L sqrt(M/T)", "version": VERSION})
        return 0
    print(f"relaxation of the Gaussian theory: {scene_text(scene)}")
    print(f"from gamma_T0 = {g_T0:g}, gamma_R0 = {g_R0:g}; stationary gamma_T = {stationary.gamma_T:.10f}, "
          f"gamma_R = {stationary.gamma_R:.10f}; time in units of L sqrt(M/T)")
    relaxation.print_table(rel)
    return 0


def run(args) -> int:
    """Run ``needlebath theory`` with its parsed arguments; output on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``needlebath theory``.

    Returns
    -------
    int
        The exit status: 0 on success.
    """
    scenes = _scenes(args)
    if args.relax:
        return _run_relax(args, scenes)
    refuse_relax_options(args)
    results = _results(scenes)
    if len(results) == 1 and not _is_grid(args):
        r = results[0]
        if args.json:
            print_json(r.to_dict())
            return 0
        print(f"Gaussian-ansatz theory (Viot & Talbot 2004, eqs 14-17): {scene_text(r.scene)}")
        print(f"  gamma_T = {r.gamma_T:.15g}")
        print(f"  gamma_R = {r.gamma_R:.15g}")
        print(f"  a       = {r.a:.15g}")
        print(f"  b       = {r.b:.15g}")
        print(f"  k       = {r.k:.15g}")
        print(f"  nu      = {r.collision_frequency:.15g}")
        print(_NOTE)
        return 0
    if args.json:
        print_json({"points": [r.to_dict() for r in results]})
        return 0
    print(f"{'alpha':>8} {'m/M':>10} {'I/ML^2':>10} {'nL^2':>8} {'gamma_T':>18} {'gamma_R':>18} "
          f"{'a':>18} {'b':>18} {'k':>12} {'nu':>12}")
    for r in results:
        s = r.scene
        print(f"{s.restitution:8.4g} {s.mass_ratio:10.4g} {s.inertia:10.4g} {s.density:8.4g} "
              f"{r.gamma_T:18.15f} {r.gamma_R:18.15f} {r.a:18.15f} {r.b:18.15f} {r.k:12.6g} "
              f"{r.collision_frequency:12.6g}")
    print(_NOTE)
    return 0


def _is_grid(args):
    import numpy as np

    return any(np.size(v) > 1 for v in (args.alpha, args.mass_ratio, args.inertia, args.density))
