"""The limits every method and the command line hold inputs to, and the checks that hold them.

A limit is defined here once: the methods' public functions check their arguments with
these functions, and the command line imports the same numbers for its own messages.
Each check raises :class:`needlebath.InputError` with one readable line.
"""

from __future__ import annotations

import math
import os
from numbers import Integral, Real

import numpy as np

from needlebath.scene import InputError, check_number

__all__ = ["MAX_COLLISIONS", "MAX_REPLICAS", "MAX_WORKERS", "MAX_TIMES", "MAX_GAMMA", "MAX_GRID",
           "check_count", "check_seed", "check_workers", "check_start", "check_times", "check_progress",
           "check_collapse_speed"]

#: Largest collision count of one call (beyond it a run would take days).
MAX_COLLISIONS = 10**12
#: Largest ensemble of one call.
MAX_REPLICAS = 100_000
#: Largest number of worker threads or processes.
MAX_WORKERS = 1024
#: Largest number of output times of a relaxation.
MAX_TIMES = 1_000_000
#: Largest starting temperature ratio gamma_T0 or gamma_R0 of a relaxation.
MAX_GAMMA = 1e6
#: Largest number of points of a command-line grid.
MAX_GRID = 100_000


def check_count(name: str, value, low: int, high: int) -> int:
    """``value`` as an int in [low, high] (a float of a whole value is accepted), or InputError.

    Parameters
    ----------
    name : str
        What the count is, for the message.
    value : int or float
        The count given (a float must be a whole number).
    low, high : int
        The closed range allowed.

    Returns
    -------
    int
        ``value`` as an int.
    """
    if isinstance(value, bool) or not isinstance(value, (Integral, Real)):
        raise InputError(f"{name} must be a whole number, got {value!r}")
    if not isinstance(value, Integral) and (not math.isfinite(value) or value != int(value)):
        raise InputError(f"{name} must be a whole number, got {value!r}")
    x = int(value)
    if not low <= x <= high:
        raise InputError(f"{name} must be in [{low}, {high:.3g}], got {x}")
    return x


def check_seed(seed) -> int:
    """A root seed: a non-negative integer.

    Parameters
    ----------
    seed : int
        A root seed, >= 0; replicas derive their streams from it.

    Returns
    -------
    int
        The seed.
    """
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def check_workers(workers) -> int:
    """Worker count in [1, MAX_WORKERS]; None means every core this process may use.

    Parameters
    ----------
    workers : int or None
        Worker threads or processes; None: every core this process may use.

    Returns
    -------
    int
        The worker count, in [1, MAX_WORKERS].
    """
    if workers is None:
        try:
            workers = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            workers = os.cpu_count() or 1
    return check_count("workers", workers, 1, MAX_WORKERS)


def check_start(gamma_T0, gamma_R0, names=("gamma_T0", "gamma_R0")) -> tuple[float, float]:
    """The starting temperature ratios of a relaxation: gamma_T0 in (0, MAX_GAMMA] and
    gamma_R0 in [0, MAX_GAMMA] (a needle that does not turn yet is a valid start).

    Parameters
    ----------
    gamma_T0, gamma_R0 : float
        Starting translational and rotational temperature ratios.
    names : tuple of str
        Their names in the message.

    Returns
    -------
    gamma_T0, gamma_R0 : float
        The checked values.
    """
    return (check_number(names[0], gamma_T0, low=0.0, high=MAX_GAMMA, high_open=False),
            check_number(names[1], gamma_R0, low=0.0, high=MAX_GAMMA, low_open=False, high_open=False))


def check_progress(progress):
    """None or a callable taking the fraction done.

    Parameters
    ----------
    progress : callable or None
        Called with the fraction done, 0 to 1.

    Returns
    -------
    callable or None
        ``progress``.
    """
    if progress is not None and not callable(progress):
        raise InputError("progress must be a callable taking the fraction done, or None")
    return progress


def check_times(times, *, max_size=MAX_TIMES):
    """A time grid (a number or a 1-D array) as a 1-D float array: finite, >= 0, non-decreasing,
    1 to ``max_size`` values.

    Raises :class:`InputError` otherwise.

    Parameters
    ----------
    times : float or array_like
        Times in units of L sqrt(M/T).
    max_size : int
        The most values allowed.

    Returns
    -------
    numpy.ndarray
        The times, shape (n,), float.
    """
    try:
        t = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise InputError("times must be an array of numbers") from None
    if t.ndim > 1:
        raise InputError(f"times must be a 1-D array of numbers, got shape {t.shape}")
    t = t.ravel()
    if t.size == 0 or t.size > max_size:
        raise InputError(f"times must hold 1 to {max_size:.0e} values, got {t.size}")
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(np.diff(t) < 0):
        raise InputError("times must be finite, >= 0 and non-decreasing")
    return t


def check_collapse_speed(value, restitution: float, name: str = "collapse_speed") -> float:
    """The v_c of the hop regularisation (or the v_s of the sliding phase), in sqrt(T/M):
    in [0, 1], and > 0 when the collisions are inelastic (without it a collapsing bounce
    sequence has infinitely many contacts).

    Parameters
    ----------
    value : float
        The speed, in sqrt(T/M).
    restitution : float
        alpha of the scene; 0 is refused when alpha < 1.
    name : str
        Its name in the message.

    Returns
    -------
    float
        The checked speed.
    """
    v = check_number(name, value, low=0.0, high=1.0, low_open=False, high_open=False)
    if v == 0.0 and restitution < 1.0:
        raise InputError(f"{name} must be > 0 when restitution < 1: without it a collapsing bounce sequence "
                         "has infinitely many contacts")
    return v
