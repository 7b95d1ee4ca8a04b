"""Argument types and the options several subcommands share (parsing only, no physics).

The limits are :mod:`needlebath.limits`' own numbers, so a value refused here is the one the
package would refuse, with a message in the command line's words.
"""

from __future__ import annotations

import argparse
import math
from fractions import Fraction

import numpy as np

from needlebath.limits import MAX_COLLISIONS, MAX_GRID, MAX_WORKERS
from needlebath.scene import InputError, Scene

#: Largest root seed (numpy.random.SeedSequence takes any non-negative integer; 63 bits
#: keep it a JSON integer that every reader parses exactly).
MAX_SEED = 2**63 - 1


def number(text: str) -> float:
    """A finite float, or a fraction such as ``1/12``.

    Parameters
    ----------
    text : str
        The number as written (``0.5``, ``1e-3``, ``1/12``).

    Returns
    -------
    float
        Its value.
    """
    t = text.strip()
    try:
        x = float(Fraction(t)) if "/" in t else float(t)
    except (ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return x


def grid(text: str) -> np.ndarray:
    """A list of numbers: ``x``, ``x1,x2,...`` or ``start:stop:count`` (inclusive linspace).

    ``start:stop:count`` with ``log`` appended (``0.01:100:9:log``) is spaced geometrically.

    Parameters
    ----------
    text : str
        The grid as written.

    Returns
    -------
    numpy.ndarray
        The values, shape (n,).
    """
    t = text.strip()
    if ":" in t:
        parts = t.split(":")
        spacing = "lin"
        if len(parts) == 4 and parts[3] in ("log", "lin"):
            spacing = parts.pop()
        if len(parts) != 3:
            raise argparse.ArgumentTypeError(f"a grid is start:stop:count[:log], got {text!r}")
        start, stop = number(parts[0]), number(parts[1])
        try:
            n = int(parts[2])
        except ValueError:
            raise argparse.ArgumentTypeError(f"grid count must be an integer, got {parts[2]!r}") from None
        if not 1 <= n <= MAX_GRID:
            raise argparse.ArgumentTypeError(f"grid count must be in [1, {MAX_GRID}], got {n}")
        if spacing == "log":
            if start <= 0 or stop <= 0:
                raise argparse.ArgumentTypeError("a log grid needs positive ends")
            return geometric_grid(start, stop, n)
        return np.linspace(start, stop, n)
    return np.array([number(p) for p in t.split(",") if p.strip()] or [number(t)])


def geometric_grid(start: float, stop: float, n: int) -> np.ndarray:
    """``numpy.geomspace(start, stop, n)`` with the same bits on every CPU.

    A grid's values enter its points' keys, hence their seeds; numpy's SIMD power differs by
    1 ulp on some CPUs (AVX-512), so the powers are taken one by one (libm), as numpy's plain
    loop takes them, and the ends are the given numbers.

    Parameters
    ----------
    start, stop : float
        Positive ends.
    n : int
        Number of values (>= 1).

    Returns
    -------
    numpy.ndarray
        Shape (n,).
    """
    exponents = np.linspace(math.log10(start), math.log10(stop), n)
    out = np.array([10.0 ** float(y) for y in exponents])
    out[0] = start
    if n > 1:
        out[-1] = stop
    return out


def count(name: str, low: int = 1, high: int = MAX_COLLISIONS):
    """An argparse type for an integer count in [low, high]; accepts ``1e6`` and ``10**6``.

    Parameters
    ----------
    name : str
        The option, for the message.
    low, high : int
        The closed range allowed.

    Returns
    -------
    callable
        The argparse type: text -> int.
    """

    def parse(text: str) -> int:
        t = text.strip().replace("_", "")
        try:
            if "**" in t:
                base, exp = t.split("**")
                x = int(base) ** int(exp)
            else:
                f = float(t)
                if not math.isfinite(f) or f != int(f):
                    raise ValueError
                x = int(f)
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"{name} must be a whole number, got {text!r}") from None
        if not low <= x <= high:
            raise argparse.ArgumentTypeError(f"{name} must be in [{low}, {high:.0e}], got {text}")
        return x

    parse.__name__ = name  # argparse names the type in its messages
    return parse


def add_scene_arguments(parser, *, density=True, grids=False, density_default=1.0):
    """--alpha, --mass-ratio, --inertia [, --density]; as grids when ``grids``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    density : bool
        Whether to add --density (n L^2).
    grids : bool
        Whether the options take grids (``start:stop:count``, lists) rather than numbers.
    density_default : float
        The default n L^2.
    """
    kind = grid if grids else number
    parser.add_argument("--alpha", type=kind, default=None if grids else 0.5, required=grids,
                        help="normal restitution coefficient in [0, 1]" + (" (grid)" if grids else " (default 0.5)"))
    parser.add_argument("--mass-ratio", type=kind, default=kind("1"),
                        help="bath point mass over needle mass m/M (default 1)")
    parser.add_argument("--inertia", type=kind, default=kind("1/12"),
                        help="moment of inertia I/(M L^2); a float or a fraction such as 1/12 (default 1/12)")
    if density:
        parser.add_argument("--density", type=kind, default=kind(str(density_default)),
                            help=f"bath density n L^2 (default {density_default:g})")


def add_seed_argument(parser, help="root seed of numpy.random.SeedSequence (default 0)"):
    """--seed: the root seed every replica's and every point's stream derives from.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    help : str
        The option's help.
    """
    parser.add_argument("--seed", type=count("seed", 0, MAX_SEED), default=0, help=help)


def add_workers_argument(parser, default, help):
    """--workers in [1, MAX_WORKERS].

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    default : int or None
        The default worker count.
    help : str
        The option's help.
    """
    parser.add_argument("--workers", type=count("workers", 1, MAX_WORKERS), default=default, help=help)


def add_relax_arguments(parser, *, points_default=101):
    """--relax and its initial state and time grid (the options of ``theory --relax``).

    The times are ``--points`` equally spaced values from 0 to ``--t-max`` in L sqrt(M/T).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    points_default : int
        The default number of times of the grid (--points).
    """
    from needlebath.limits import MAX_TIMES
    parser.add_argument("--relax", action="store_true",
                        help="the relaxation gamma_T(t), gamma_R(t) from --gamma-T0, --gamma-R0 instead of the "
                             "stationary state (one scene)")
    parser.add_argument("--gamma-T0", type=number, default=None, help="initial gamma_T for --relax (default 1)")
    parser.add_argument("--gamma-R0", type=number, default=None, help="initial gamma_R for --relax (default 1)")
    parser.add_argument("--t-max", type=number, default=None,
                        help="last time for --relax in L sqrt(M/T) (default: 10 slowest decay times of the "
                             "linearised balance of the theory, longer if needed for the theory to reach the "
                             "stationary state within 1e-4)")
    parser.add_argument("--points", type=count("points", 2, MAX_TIMES), default=points_default,
                        help=f"number of output times for --relax, including t = 0 (default {points_default})")


def refuse_relax_options(args):
    """InputError when an option of --relax is given without it.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    for flag, value in (("--gamma-T0", args.gamma_T0), ("--gamma-R0", args.gamma_R0), ("--t-max", args.t_max)):
        if value is not None:
            raise InputError(f"{flag} only applies with --relax")


def add_quiet_argument(parser):
    """--quiet: no progress bar (there is none anyway when stderr is not a terminal).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="no progress bar (none is drawn when stderr is not a terminal)")


def scene_from_args(args) -> Scene:
    """The Scene named by scalar --alpha/--mass-ratio/--inertia[/--density].

    Parameters
    ----------
    args : argparse.Namespace
        The parsed scene options.

    Returns
    -------
    Scene
        The scene.
    """
    return Scene(restitution=args.alpha, mass_ratio=args.mass_ratio, inertia=args.inertia,
                 density=getattr(args, "density", 1.0))


__all__ = ["number", "grid", "count", "add_scene_arguments", "add_seed_argument", "add_workers_argument",
           "add_relax_arguments", "refuse_relax_options", "add_quiet_argument", "scene_from_args", "InputError",
           "MAX_SEED"]


def scene_grid(args):
    """The scenes of the outer product of --alpha, --mass-ratio, --inertia, --density grids.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options whose ``alpha``, ``mass_ratio``, ``inertia``, ``density`` are grids.

    Returns
    -------
    list of Scene
        The scenes, alpha slowest; each value validated by :class:`~needlebath.scene.Scene`
        (one-line errors).

    Raises
    ------
    InputError
        For a grid of more than ``MAX_GRID`` points.
    """
    axes = [np.atleast_1d(v) for v in (args.alpha, args.mass_ratio, args.inertia, args.density)]
    size = int(np.prod([len(v) for v in axes], dtype=float))
    if size > MAX_GRID:
        raise InputError(f"the grid has {size} points, more than {MAX_GRID}")
    mesh = [v.ravel() for v in np.meshgrid(*axes, indexing="ij")]
    return [Scene(restitution=float(al), mass_ratio=float(m), inertia=float(i), density=float(n))
            for al, m, i, n in zip(*mesh)]
