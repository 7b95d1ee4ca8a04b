"""``needlebath theory``: the Gaussian-ansatz theory (eqs 14-17), stationary or relaxing."""

from __future__ import annotations

from needlebath.validation.cli_common import InputError, count, grid, number, print_json

#: Largest outer-product grid the command accepts (printing, not solving, sets the limit).
MAX_POINTS = 100_000

_NOTE = ("gamma_T = <M v^2>/(2T), gamma_R = <I omega^2>/T: needle temperatures over the bath's; "
         "a, b: eqs (16)-(17); k = L^2/(4 I (1/m + 1/M)); nu: mean collision rate per unit "
         "time L sqrt(M/T)")


def add_parser(subparsers):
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
    p.add_argument("--relax", action="store_true",
                   help="integrate the relaxation from --gamma-T0, --gamma-R0 instead (one scene)")
    p.add_argument("--gamma-T0", type=number, default=None, help="initial gamma_T for --relax (default 1)")
    p.add_argument("--gamma-R0", type=number, default=None, help="initial gamma_R for --relax (default 1)")
    p.add_argument("--t-max", type=number, default=None,
                   help="last time for --relax (default: 10 slowest decay times of the linearised balance, "
                        "longer if needed to reach the stationary state within 1e-4)")
    p.add_argument("--points", type=count("points", 2, 10**6), default=101,
                   help="number of output times for --relax, including t = 0 (default 101)")
    p.add_argument("--json", action="store_true",
                   help='print JSON: one object for one scene, {"points": [...]} for a grid')
    p.set_defaults(run=run)
    return p


def _scenes(args):
    import numpy as np

    from needlebath.scene import Scene

    axes = [np.atleast_1d(v) for v in (args.alpha, args.mass_ratio, args.inertia, args.density)]
    size = int(np.prod([len(v) for v in axes], dtype=float))
    if size > MAX_POINTS:
        raise InputError(f"the grid has {size} points, more than {MAX_POINTS}")
    mesh = [v.ravel() for v in np.meshgrid(*axes, indexing="ij")]
    # Scene validates each value (alpha in [0, 1], positive finite m, I, n): one-line errors
    return [Scene(restitution=float(al), mass_ratio=float(m), inertia=float(i), density=float(n))
            for al, m, i, n in zip(*mesh)]


def _results(scenes):
    """TheoryResult per scene, via the vectorised solver (one call for the whole grid)."""
    import time

    import numpy as np

    from needlebath.theory.gaussian import TheoryResult, solve, solve_grid
    from needlebath.result import Cost, Provenance

    if len(scenes) == 1:
        return [solve(scenes[0])]
    t0 = time.perf_counter()
    g = solve_grid(np.array([s.restitution for s in scenes]), np.array([s.mass_ratio for s in scenes]),
                   np.array([s.inertia for s in scenes]), density=np.array([s.density for s in scenes]))
    cost = Cost(wall_seconds=(time.perf_counter() - t0) / len(scenes))
    prov = Provenance.of("theory", None, root_finder="illinois")
    return [TheoryResult(s, float(g["gamma_T"][i]), float(g["gamma_R"][i]), float(g["a"][i]),
                         float(g["b"][i]), float(g["k"][i]), cost, prov,
                         float(g["collision_frequency"][i])) for i, s in enumerate(scenes)]


def _run_relax(args, scenes) -> int:
    import numpy as np

    from needlebath.theory import relax, relaxation_times, solve
    from needlebath.result import VERSION
    from needlebath.scene import check_number

    if len(scenes) != 1:
        raise InputError("--relax takes one scene: give single values of --alpha, --mass-ratio, "
                         "--inertia and --density")
    scene = scenes[0]
    g_T0 = 1.0 if args.gamma_T0 is None else check_number("--gamma-T0", args.gamma_T0, low=0.0, high=1e6,
                                                         high_open=False)
    g_R0 = 1.0 if args.gamma_R0 is None else check_number("--gamma-R0", args.gamma_R0, low=0.0, high=1e6,
                                                         low_open=False, high_open=False)
    stationary = solve(scene)
    tau_slow = relaxation_times(scene)[0]  # slowest decay time at the stationary state
    if args.t_max is None:
        # 10 slowest decay times, lengthened until the end is within 1e-4 of the stationary
        # state (far from it the decay can be slower than the linearised one)
        t_max = 10.0 * tau_slow
        for _ in range(8):
            end = relax(scene, g_T0, g_R0, [0.0, t_max])
            if (abs(end.gamma_T[-1] / stationary.gamma_T - 1.0) < 1e-4
                    and abs(end.gamma_R[-1] / stationary.gamma_R - 1.0) < 1e-4):
                break
            t_max *= 2.0
    else:
        t_max = check_number("--t-max", args.t_max, low=0.0, high=1e6 * tau_slow, high_open=False,
                             unit="L sqrt(M/T); at most 1e6 slowest relaxation times")
    times = np.linspace(0.0, t_max, args.points)
    rel = relax(scene, g_T0, g_R0, times)
    if args.json:
        print_json({"method": "theory", "kind": "relaxation", "scene": scene.to_dict(),
                    "gamma_T0": g_T0, "gamma_R0": g_R0, "t_max": t_max,
                    "times": rel.times, "gamma_T": rel.gamma_T, "gamma_R": rel.gamma_R,
                    "stationary": {"gamma_T": stationary.gamma_T, "gamma_R": stationary.gamma_R},
                    "time_unit": "L sqrt(M/T)", "version": VERSION})
        return 0
    print(f"relaxation of the Gaussian theory: {_scene_text(scene)}")
    print(f"from gamma_T0 = {g_T0:g}, gamma_R0 = {g_R0:g}; stationary gamma_T = {stationary.gamma_T:.10f}, "
          f"gamma_R = {stationary.gamma_R:.10f}; time in units of L sqrt(M/T)")
    print(f"{'t':>14} {'gamma_T':>16} {'gamma_R':>16}")
    for t, gt, gr in zip(rel.times, rel.gamma_T, rel.gamma_R):
        print(f"{t:14.6g} {gt:16.12f} {gr:16.12f}")
    return 0


def _scene_text(s):
    return (f"alpha = {s.restitution:g}, m/M = {s.mass_ratio:g}, I/(M L^2) = {s.inertia:.6g}, "
            f"n L^2 = {s.density:g}")


def run(args) -> int:
    scenes = _scenes(args)
    if args.relax:
        return _run_relax(args, scenes)
    for flag, value in (("--gamma-T0", args.gamma_T0), ("--gamma-R0", args.gamma_R0), ("--t-max", args.t_max)):
        if value is not None:
            raise InputError(f"{flag} only applies with --relax")
    results = _results(scenes)
    if len(results) == 1 and not _is_grid(args):
        r = results[0]
        if args.json:
            print_json(r.to_dict())
            return 0
        print(f"Gaussian-ansatz theory (Viot & Talbot 2004, eqs 14-17): {_scene_text(r.scene)}")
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
