"""What several subcommands print: JSON records and values with their error bars."""

from __future__ import annotations

import json
import math
import sys


def print_json(obj) -> None:
    """One JSON document on stdout (NaN and inf refused: a record holds finite numbers or null).

    Parameters
    ----------
    obj : object
        The record (made JSON-ready by :func:`needlebath.result.jsonable`).
    """
    from needlebath.result import jsonable
    json.dump(jsonable(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def value_error(est, digits=5, why="n/a (one replica)") -> str:
    """``value +- error`` of an Estimate with enough digits to show the error's two leading figures.

    Parameters
    ----------
    est : Estimate
        The value and its error bar.
    digits : int
        Decimals when the error is 0 or not finite.
    why : str
        What to print for a missing error bar.

    Returns
    -------
    str
        The text.
    """
    if not math.isfinite(est.error):
        return f"{est.value:.{digits}f} +- {why}"
    if est.error > 0:
        digits = max(digits, min(15, 1 - math.floor(math.log10(est.error))))
    return f"{est.value:.{digits}f} +- {est.error:.{digits}f}"


def scene_text(s) -> str:
    """The scene in one line: alpha, m/M, I/(M L^2), n L^2.

    Parameters
    ----------
    s : Scene
        The scene.

    Returns
    -------
    str
        The line.
    """
    return (f"alpha = {s.restitution:g}, m/M = {s.mass_ratio:g}, I/(M L^2) = {s.inertia:.6g}, "
            f"n L^2 = {s.density:g}")


__all__ = ["print_json", "value_error", "scene_text"]
