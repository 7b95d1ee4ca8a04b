"""Compiled scalar kernels of the Gaussian theory: the integrals of eqs (14)-(15) at one
(a, k), Brent's root of eq (15) on [0, 1], and one scene's a, b, gamma_T, gamma_R.

They follow :func:`needlebath.theory.integrals.integrals` branch for branch (k = 0,
Gauss-Legendre in x, composite Gauss-Legendre in theta for a > 1, closed forms; the
module docstring of :mod:`needlebath.theory.integrals` derives them) and scipy's
``brentq`` step for step, so :func:`needlebath.theory.solve` gives the numbers of the
plain route, quadrature arrays + ``scipy.optimize.brentq``, that the tests hold them
against (1e-12 relative). Inputs are validated by the public functions before they run.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath._numba import jit
from needlebath.scene import M
from needlebath.theory.integrals import _TG, _TW, _WG, _XG, B_QUAD, K_SMALL, N_PANELS

#: Relative tolerance of the root of eq (15): scipy's smallest allowed, 4 eps.
RTOL = 4.0 * np.finfo(float).eps
#: Absolute tolerance of the root (as in :func:`needlebath.theory.solve`'s reference).
XTOL = 1e-300
#: Brent iterations before the root finder reports failure (it needs ~10).
MAXITER = 200


@jit(inline="always")
def _asinh_ratio(b):
    """A(b) = asinh(sqrt b)/sqrt b for b >= 0 (series below 1e-4)."""
    if b < 1e-4:
        return 1.0 + b * (-1.0 / 6.0 + b * (3.0 / 40.0 + b * (-5.0 / 112.0)))
    rb = math.sqrt(b)
    return math.asinh(rb) / rb


@jit()
def _closed(a, k):
    """The closed forms of J1, I1..I4 for k > 0 (integrals module docstring)."""
    c = 1.0 - a
    b = a * k
    opb = 1.0 + b
    r = 1.0 / math.sqrt(opb)
    A = _asinh_ratio(b)
    J1 = 0.5 * (math.sqrt(opb) + A)
    z = c * k / opb
    if abs(z) < 1e-3:
        F = 1.0 + z * (-1.0 / 3 + z * (1.0 / 5 + z * (-1.0 / 7 + z * (1.0 / 9 + z * (-1.0 / 11)))))
    elif z > 0.0:
        root = math.sqrt(z)
        F = math.atan(root) / root
    else:
        root = math.sqrt(-z)
        F = math.asinh(math.sqrt(-c * k / (1.0 + k))) / root
    if a > 1.0:
        sq_a, sq_c = math.sqrt(a), math.sqrt(a - 1.0)
        sigma = sq_a + sq_c
        D = math.asinh(math.sqrt(k * (1.0 + a * k)) / math.sqrt(sigma**2 + k * (2.0 * sigma * sq_a - 1.0)))
        I1 = (sq_c * D + math.asinh(math.sqrt(a * k)) / sigma) / math.sqrt(k)
    else:
        I1 = a * A + c * r * F
    Q2T = r * (opb / (2.0 * (1.0 + k)) + 0.5 * F)
    I2 = a * I1 + c * Q2T
    I3 = (J1 - I1) / k
    I4 = a * I3 + c * (I1 - Q2T) / k
    return J1, I1, I2, I3, I4


@jit()
def _gauss_x(a, k):
    """Gauss-Legendre in x on [-1, 1] (integrands even), for max(k, a k) small."""
    s0 = s1 = s2 = s3 = s4 = 0.0
    for i in range(_XG.size):
        x2 = _XG[i] * _XG[i]
        u = 1.0 + k * x2
        w = 1.0 + a * k * x2
        sw = math.sqrt(w)
        wt = 0.5 * _WG[i]
        f1 = sw / u
        f2 = sw * w / (u * u)
        s0 += sw * wt
        s1 += f1 * wt
        s2 += f2 * wt
        s3 += x2 * f1 * wt
        s4 += x2 * f2 * wt
    return s0, s1, s2, s3, s4


@jit()
def _gauss_theta(a, k):
    """Composite Gauss-Legendre in theta, x = sinh(theta)/sqrt(a k), for a > 1."""
    b = a * k
    h = math.asinh(math.sqrt(b)) / N_PANELS
    scale = 0.5 * h / math.sqrt(b)
    s0 = s1 = s2 = s3 = s4 = 0.0
    for p in range(N_PANELS):
        for j in range(_TG.size):
            sh = math.sinh(h * (p + 0.5 * (_TG[j] + 1.0)))
            sh2 = sh * sh
            ch2 = 1.0 + sh2  # cosh^2 = w
            x2 = sh2 / b
            u = 1.0 + sh2 / a  # 1 + k x^2
            f0 = ch2 * (scale * _TW[j])
            f1 = f0 / u
            f2 = f1 * ch2 / u
            s0 += f0
            s1 += f1
            s2 += f2
            s3 += x2 * f1
            s4 += x2 * f2
    return s0, s1, s2, s3, s4


@jit()
def integrals(a, k):
    """J1, I1, I2, I3, I4 at one (a >= 0, k >= 0), the branches of the integrals module."""
    if k == 0.0:
        return 1.0, 1.0, 1.0, 1.0 / 3.0, 1.0 / 3.0
    b = a * k
    if (a <= 1.0 and k <= K_SMALL) or (a > 1.0 and b <= 0.1):
        return _gauss_x(a, k)
    if a > 1.0 and b <= B_QUAD:
        return _gauss_theta(a, k)
    return _closed(a, k)


@jit(inline="always")
def _eq15(a, beta, k):
    """h(a) - beta = a I3/I4 - beta, eq (15) scaled by 1/I4."""
    _, _, _, I3, I4 = integrals(a, k)
    return a * I3 / I4 - beta


@jit()
def root_eq15(beta, k):
    """Root of eq (15) on [0, 1] by Brent's method (scipy's brentq, step for step).

    Returns (a, converged); g(0) < 0 <= g(1) (gaussian module docstring) brackets it.
    """
    xpre, xcur = 0.0, 1.0
    fpre, fcur = _eq15(xpre, beta, k), _eq15(xcur, beta, k)
    xblk = fblk = spre = scur = 0.0
    if fpre == 0.0:
        return xpre, True
    if fcur == 0.0:
        return xcur, True
    if (fpre < 0.0) == (fcur < 0.0):
        return xcur, False
    for _ in range(MAXITER):
        if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = 0.5 * (XTOL + RTOL * abs(xcur))
        sbis = 0.5 * (xblk - xcur)
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur, True
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # secant
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # inverse quadratic interpolation
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        fcur = _eq15(xcur, beta, k)
    return xcur, False


@jit()
def solve_scene(alpha, mass_ratio, k):
    """One scene's (a, b, gamma_T, gamma_R, J1 at a, converged) from eqs (14)-(17)."""
    beta = 0.5 * (1.0 + alpha)
    if alpha == 1.0:
        a, ok = 1.0, True  # g(1) = 0 exactly: equipartition
    else:
        a, ok = root_eq15(beta, k)
    J1, I1, I2, _, _ = integrals(a, k)
    b = 1.0 if alpha == 1.0 else beta * (I2 / I1)
    gamma_T = b * M / (M + mass_ratio * (1.0 - b))
    gamma_R = a * (M + mass_ratio * gamma_T) / (M + mass_ratio)
    return a, b, gamma_T, gamma_R, J1, ok


@jit()
def solve_scenes(alpha, mass_ratio, k, out):
    """:func:`solve_scene` over 1-d arrays; out[:, i] = (a, b, gamma_T, gamma_R, J1).

    Returns the number of scenes whose root did not converge.
    """
    failed = 0
    for i in range(alpha.size):
        a, b, gT, gR, J1, ok = solve_scene(alpha[i], mass_ratio[i], k[i])
        out[0, i], out[1, i], out[2, i], out[3, i], out[4, i] = a, b, gT, gR, J1
        if not ok:
            failed += 1
    return failed
