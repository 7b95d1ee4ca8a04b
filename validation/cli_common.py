"""Argument types and helpers shared by the subcommands (parsing only, no physics)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from fractions import Fraction

import numpy as np

from needlebath.scene import InputError, Scene

#: Largest collision count accepted on the command line ("absurd sizes" are refused).
MAX_COLLISIONS = 10**12
#: Largest number of replicas or workers accepted on the command line.
MAX_REPLICAS = 100_000
MAX_WORKERS = 1024


def number(text: str) -> float:
    """A finite float, or a fraction such as ``1/12``."""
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
            count = int(parts[2])
        except ValueError:
            raise argparse.ArgumentTypeError(f"grid count must be an integer, got {parts[2]!r}") from None
        if not 1 <= count <= 100_000:
            raise argparse.ArgumentTypeError(f"grid count must be in [1, 100000], got {count}")
        if spacing == "log":
            if start <= 0 or stop <= 0:
                raise argparse.ArgumentTypeError("a log grid needs positive ends")
            return np.geomspace(start, stop, count)
        return np.linspace(start, stop, count)
    return np.array([number(p) for p in t.split(",") if p.strip()] or [number(t)])


def count(name: str, low: int = 1, high: int = MAX_COLLISIONS):
    """An argparse type for an integer count in [low, high]; accepts ``1e6`` and ``10**6``."""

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
    """--alpha, --mass-ratio, --inertia [, --density]; as grids when ``grids``."""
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


def add_quiet_argument(parser):
    """--quiet: no progress bar (there is none anyway when stderr is not a terminal)."""
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="no progress bar (none is drawn when stderr is not a terminal)")


def scene_from_args(args) -> Scene:
    """The Scene named by scalar --alpha/--mass-ratio/--inertia[/--density]."""
    return Scene(restitution=args.alpha, mass_ratio=args.mass_ratio, inertia=args.inertia,
                 density=getattr(args, "density", 1.0))


def print_json(obj) -> None:
    from needlebath.result import jsonable
    json.dump(jsonable(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


__all__ = ["number", "grid", "count", "add_scene_arguments", "add_quiet_argument", "scene_from_args", "print_json",
           "InputError", "MAX_COLLISIONS", "MAX_REPLICAS", "MAX_WORKERS"]
