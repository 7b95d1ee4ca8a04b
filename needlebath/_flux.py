"""The equilibrium flux of bath points into the needle's disk, and of their kinetic energy,
at a given needle velocity: the denominators of the MD's arrival measures (numba).

A disk of diameter L moving at velocity v through an equilibrium bath (density n, a
two-dimensional Maxwellian of thermal speed sd = sqrt(T/m) per component) takes in points
at the rate n L E|u - v| and kinetic energy at the rate n L E[|u - v| m u^2/2]. With
w = u - v ~ N(-v, sd^2), polar coordinates (r, phi) about w = 0 and s = |v| / sd, the angle
integrals are Bessel functions, so that (exp(-r^2/2 - s r cos(phi) - s^2/2) integrated over
phi is 2 pi exp(-(r - s)^2/2) i0e(r s), and with a cos(phi) factor -2 pi ... i1e(r s)):

    f1(s) = E|w| / sd          = int_0^inf r^2 exp(-(r - s)^2/2) i0e(r s) dr,
    E|w|^3 / sd^3              = int_0^inf r^4 exp(-(r - s)^2/2) i0e(r s) dr,
    E[|w| w.v] / sd^3          = -s int_0^inf r^3 exp(-(r - s)^2/2) i1e(r s) dr,
    f2(s) = E[|w| |u|^2] / sd^3 = E|w|^3/sd^3 + 2 E[|w| w.v]/sd^3 + s^2 f1(s)

(u = w + v). The checks: f1(0) = sqrt(pi/2) and f2(0) = 3 sqrt(pi/2) (the moments of the
two-dimensional Maxwell speed); f1(s) -> s and f2(s) -> 2 s as s -> inf. The integrals are
taken once, by Gauss-Legendre quadrature over [max(0, s - 14), s + 14] (the integrands
are smooth and negligible beyond), on a grid of s; the kernels interpolate the table
linearly (:func:`flux_moments`), the asymptotic forms beyond its end.
"""

from __future__ import annotations


import numpy as np
from scipy.special import i0e, i1e

from needlebath._numba import jit

__all__ = ["flux_integrals", "flux_moments", "flux_moments_array", "equilibrium_entry_rates", "S_MAX", "S_STEP"]

#: The table's grid of s = |v| / sd: 0 to S_MAX in steps of S_STEP.
S_MAX = 60.0
S_STEP = 0.01
_NODES = 160


def flux_integrals(s):
    """(f1, f2) of the module docstring at the speeds ``s`` = |v| / sd (array), by
    quadrature (plain numpy; the reference of the table)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    x, wq = np.polynomial.legendre.leggauss(_NODES)
    lo = np.maximum(0.0, s - 14.0)[:, None]
    hi = (s + 14.0)[:, None]
    r = lo + 0.5 * (x[None, :] + 1.0) * (hi - lo)
    w = 0.5 * wq[None, :] * (hi - lo)
    g = np.exp(-0.5 * (r - s[:, None]) ** 2)
    rs = r * s[:, None]
    b0 = i0e(rs)
    b1 = i1e(rs)
    f1 = np.sum(w * r ** 2 * g * b0, axis=1)
    m3 = np.sum(w * r ** 4 * g * b0, axis=1)
    cross = -s * np.sum(w * r ** 3 * g * b1, axis=1)
    f2 = m3 + 2.0 * cross + s * s * f1
    return f1, f2


_GRID = np.arange(0.0, S_MAX + 0.5 * S_STEP, S_STEP)
_F1, _F2 = flux_integrals(_GRID)
_NGRID = _GRID.size


@jit(inline="always")
def flux_moments(s):
    """(f1(s), f2(s)) by linear interpolation in the table (relative error below 1e-5), and
    by the asymptotic forms f1 = s + 1/(2s), f2 = 2s + 2/s beyond S_MAX."""
    x = s / S_STEP
    k = int(x)
    if k >= _NGRID - 1:
        return s + 0.5 / s, 2.0 * s + 2.0 / s
    t = x - k
    return _F1[k] + t * (_F1[k + 1] - _F1[k]), _F2[k] + t * (_F2[k + 1] - _F2[k])


def flux_moments_array(s):
    """(f1(s), f2(s)) of the module docstring at the speeds ``s`` = |v| / sd (array), by the
    same table and asymptotic forms as :func:`flux_moments` (plain numpy, vectorised: the
    fed rung's solve evaluates them over the needle's speed distribution).

    Parameters
    ----------
    s : array_like
        Needle speed over the bath's thermal speed per component, >= 0.

    Returns
    -------
    (f1, f2) : ndarray, ndarray
        E|u - v| / sd and E[|u - v| |u|^2] / sd^3, shaped like ``s``.
    """
    s = np.asarray(s, dtype=float)
    inside = s < _GRID[-1]
    safe = np.where(inside, s, 1.0)
    far = np.where(inside, 1.0, s)
    f1 = np.where(inside, np.interp(safe, _GRID, _F1), far + 0.5 / far)
    f2 = np.where(inside, np.interp(safe, _GRID, _F2), 2.0 * far + 2.0 / far)
    return f1, f2


@jit(inline="always")
def equilibrium_entry_rates(speed, sd, m):
    """Per unit bath density and needle length: the rate n L E|u - v| at which an equilibrium
    bath of thermal speed ``sd`` per component enters the disk of a needle moving at
    ``speed``, and the rate n L E[|u - v| m u^2/2] of the kinetic energy it brings (point
    mass ``m``). The denominators of the arrival measures, accumulated over the needle's
    flights by every rung that tallies entries (the MD, the fed encounter rung).

    Returns (sd f1(speed/sd), (m sd^3/2) f2(speed/sd))."""
    f1, f2 = flux_moments(speed / sd)
    return sd * f1, 0.5 * m * sd * sd * sd * f2
