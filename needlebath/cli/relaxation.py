"""``--relax`` of ``theory``, ``dsmc`` and ``md``: the initial state, the time grid and the table.

Every method relaxes from (--gamma-T0, --gamma-R0) on the same grid: ``--points`` equally
spaced times from 0 to ``--t-max``, in units of L sqrt(M/T). The default ``--t-max`` is the
theory's: 10 slowest decay times of its linearised balance at the stationary state,
doubled until the theory's curves end within 1e-4 of the stationary state.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath.limits import MAX_GAMMA
from needlebath.scene import check_number


def initial_state(args) -> tuple[float, float]:
    """(gamma_T0, gamma_R0): default 1, 1; gamma_T0 in (0, MAX_GAMMA], gamma_R0 in [0, MAX_GAMMA].

    Parameters
    ----------
    args : argparse.Namespace
        The parsed --gamma-T0, --gamma-R0.

    Returns
    -------
    gamma_T0, gamma_R0 : float
        The starting temperature ratios.
    """
    g_T0 = 1.0 if args.gamma_T0 is None else check_number("--gamma-T0", args.gamma_T0, low=0.0, high=MAX_GAMMA,
                                                         high_open=False)
    g_R0 = 1.0 if args.gamma_R0 is None else check_number("--gamma-R0", args.gamma_R0, low=0.0, high=MAX_GAMMA,
                                                         low_open=False, high_open=False)
    return g_T0, g_R0


def time_grid(args, scene, g_T0: float, g_R0: float) -> tuple[np.ndarray, float]:
    """(times, t_max) of --points and --t-max (the theory's default when --t-max is not given).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed --points and --t-max.
    scene : Scene
        The scene (its theory gives the default t_max).
    g_T0, g_R0 : float
        The starting temperature ratios.

    Returns
    -------
    times : numpy.ndarray
        From 0 to t_max, shape (points,), in L sqrt(M/T).
    t_max : float
        The last time, in L sqrt(M/T).
    """
    from needlebath.theory import relax, relaxation_times, solve
    from needlebath.theory.relaxation import MAX_RELAXATION_TIMES

    tau_slow = relaxation_times(scene)[0]  # slowest decay time at the stationary state
    if args.t_max is None:
        # far from the stationary state the decay can be slower than the linearised one
        stationary = solve(scene)
        t_max = 10.0 * tau_slow
        for _ in range(8):
            end = relax(scene, g_T0, g_R0, [0.0, t_max])
            if (abs(end.gamma_T[-1] / stationary.gamma_T - 1.0) < 1e-4
                    and abs(end.gamma_R[-1] / stationary.gamma_R - 1.0) < 1e-4):
                break
            t_max *= 2.0
    else:
        t_max = check_number("--t-max", args.t_max, low=0.0, high=MAX_RELAXATION_TIMES * tau_slow,
                             high_open=False, unit=f"L sqrt(M/T); at most {MAX_RELAXATION_TIMES:.0e} slowest relaxation times")
    return np.linspace(0.0, t_max, args.points), t_max


def print_table(rel) -> None:
    """t, gamma_T, gamma_R, one row per time, with the error bars when the ensemble has them.

    Parameters
    ----------
    rel : Relaxation
        The relaxation to print.
    """
    errors = rel.gamma_T_err is not None and rel.gamma_R_err is not None
    if not errors:
        print(f"{'t':>14} {'gamma_T':>16} {'gamma_R':>16}")
        for t, gt, gr in zip(rel.times, rel.gamma_T, rel.gamma_R):
            print(f"{t:14.6g} {gt:16.12f} {gr:16.12f}")
        return
    print(f"{'t':>14} {'gamma_T':>10} {'+-':>9} {'gamma_R':>10} {'+-':>9}")
    for t, gt, et, gr, er in zip(rel.times, rel.gamma_T, rel.gamma_T_err, rel.gamma_R, rel.gamma_R_err):
        print(f"{t:14.6g} {gt:10.6f} {_err(et):>9} {gr:10.6f} {_err(er):>9}")


def _err(e) -> str:
    return f"{e:9.6f}" if math.isfinite(e) else "n/a"


def replicas_default(function) -> int:
    """The ensemble size a package's relax function uses when none is given.

    Parameters
    ----------
    function : callable
        ``dsmc.relax`` or ``explicit_md.relax``.

    Returns
    -------
    int
        Its default ``replicas``.
    """
    import inspect
    return inspect.signature(function).parameters["replicas"].default


__all__ = ["initial_state", "time_grid", "print_table", "replicas_default"]
