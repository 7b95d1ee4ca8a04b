"""The integrals of eqs (14)-(15) of Viot & Talbot (PRE 69, 2004) and the collision-rate
integral J1, evaluated to rounding accuracy for all a >= 0 and k >= 0.

With u = 1 + k x^2 and w = 1 + a k x^2 (x = 2 lambda / L in [0, 1]),::

    J1 = int_0^1 sqrt(w) dx              I1 = int_0^1 sqrt(w) / u dx
    I2 = int_0^1 w^{3/2} / u^2 dx        I3 = int_0^1 x^2 sqrt(w) / u dx
    I4 = int_0^1 x^2 w^{3/2} / u^2 dx

Derivation of the closed forms (Appendix B of the paper has misprints and covers a < 1
only, so none of it is used). Put t = sqrt(k) x and s = t / sqrt(1 + a t^2); then
p = 1 - a s^2 = 1/w and q = 1 + c s^2 = u/w with c = 1 - a, and the identity
a q + c p = 1 (it is 1 + a k x^2 = a (1 + k x^2) + (1 - a)) splits every integrand
into partial fractions with polynomial (never 1/c) coefficients::

    sqrt(k) J1 = int_0^S ds / p^2,       sqrt(k) I1 = int_0^S ds / (p q) = a P1 + c Q1,
    sqrt(k) I2 = int_0^S ds / (p q^2) = a^2 P1 + a c Q1 + c Q2,

S^2 = k / (1 + a k), P1 = int_0^S ds/p = asinh(sqrt(ak)) / sqrt(a), Q1 = int_0^S ds/q
= S F(c S^2), F(z) = arctan(sqrt z)/sqrt z (z > 0), artanh(sqrt(-z))/sqrt(-z) (z < 0),
Q2 = int_0^S ds/q^2 = S/(2 q(S)) + Q1/2, q(S) = (1 + k)/(1 + a k). Hence::

    J1 = sqrt(1 + b)/2 + A(b)/2,         A(b) = asinh(sqrt b)/sqrt b,  b = a k,
    I1 = a A(b) + c r F,                 r = 1/sqrt(1 + b),  F = F(c k/(1 + b)),
    I2 = a I1 + c r [(1 + b)/(2 (1 + k)) + F/2],
    I3 = (J1 - I1) / k,                  (x^2/u = (1 - 1/u)/k)
    I4 = a I3 + c (I1 - r [(1 + b)/(2 (1 + k)) + F/2]) / k
         (x^2 w^{3/2}/u^2 = [a sqrt(w) + c sqrt(w)/u - w^{3/2}/u^2] / k, so the paper's
          "I2 + k I4 = a J1 + (a - 1) I1" should read "I2 + k I4 = a J1 + (1 - a) I1").

Numerical branches (each checked against ``scipy.integrate.quad`` in the tests):

* k = 0 exactly: J1 = I1 = I2 = 1, I3 = I4 = 1/3.
* a <= 1, k <= K_SMALL: the closed forms of I3, I4 divide a difference by k (0/0 as
  k -> 0), so a Gauss-Legendre rule is used instead. The integrands are analytic in a
  disk of radius 1/sqrt(k) >= 4.4 around x = 0 (poles at x = +-i/sqrt(k), branch points
  at +-i/sqrt(ak)), so N_GAUSS symmetric nodes on [-1, 1] converge like 9^(-2 N): exact to
  rounding, and this branch is the "series in k" without truncation choices.
* a <= 1, k > K_SMALL: the closed forms. Every term is non-negative for c = 1 - a >= 0,
  so there is no cancellation except the 1/k one in I3, I4, bounded by 1/K_SMALL = 20.
  a -> 1 is no special case: F(z) -> 1 - z/3 + z^2/5 (series used for abs(z) < 1e-3), no
  1/(1 - a) appears anywhere. k up to 1e7 and beyond is fine: all arguments are formed
  without cancellation (arctan, asinh instead of log of differences).
* a > 1: for c < 0 the partial fractions subtract nearly equal terms (a P1 - abs(c) Q1 loses
  about log10(a) digits at small k), so for b = a k <= B_QUAD the integrals are
  computed by composite Gauss-Legendre in theta with x = sinh(theta)/sqrt(b): then
  sqrt(w) = cosh(theta) and the only singularities are poles at
  theta = acosh(sqrt a) +- i pi/2, a fixed distance pi/2 from the real axis whatever a
  and k (for b <= 0.1 the plain x rule above is used: singularities >= 3 away).
  For b > B_QUAD (where the theta interval gets long, k > 1e10/a) the closed
  forms are used, with I1 in the cancellation-free form
  sqrt(k) I1 = sqrt(a - 1) asinh(...) + asinh(sqrt b) / (sqrt a + sqrt(a - 1)).

The physics only needs a in [0, 1] (the root of eq 15 lies there, see
:func:`theory.gaussian.solve`); a > 1 is supported for completeness.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Integrals", "integrals", "K_SMALL", "B_QUAD"]

#: Below this k (for a <= 1) the integrals are computed by Gauss-Legendre quadrature,
#: above it by the closed forms (which lose at most a factor 1/K_SMALL to cancellation).
K_SMALL = 0.05
#: For a > 1 and a k <= B_QUAD, composite Gauss-Legendre in theta (see module docstring).
B_QUAD = 1e10
#: Gauss-Legendre nodes on [-1, 1] for the small-k branch (even integrands).
N_GAUSS = 24
#: Panels and nodes per panel of the theta rule (panel length <= asinh(1e5)/8 = 1.5,
#: poles pi/2 away: Bernstein ellipse rho >= 3, 20 nodes give rho^-40 < 1e-19).
N_PANELS = 8
N_PANEL_NODES = 20

_XG, _WG = np.polynomial.legendre.leggauss(N_GAUSS)
_TG, _TW = np.polynomial.legendre.leggauss(N_PANEL_NODES)


class Integrals(NamedTuple):
    """The five integrals at given (a, k); each an array of the broadcast shape."""

    J1: np.ndarray
    """int_0^1 sqrt(1 + a k x^2) dx (collision rate)."""
    I1: np.ndarray
    """int_0^1 sqrt(1 + a k x^2) / (1 + k x^2) dx (eq 14, left)."""
    I2: np.ndarray
    """int_0^1 (1 + a k x^2)^{3/2} / (1 + k x^2)^2 dx (eq 14, right)."""
    I3: np.ndarray
    """int_0^1 x^2 sqrt(1 + a k x^2) / (1 + k x^2) dx (eq 15, left)."""
    I4: np.ndarray
    """int_0^1 x^2 (1 + a k x^2)^{3/2} / (1 + k x^2)^2 dx (eq 15, right)."""


def _asinh_ratio(b):
    """A(b) = asinh(sqrt b)/sqrt b for b >= 0 (1 at b = 0)."""
    b = np.asarray(b, dtype=float)
    small = b < 1e-4
    bs = np.where(small, 1.0, b)
    rb = np.sqrt(bs)
    out = np.arcsinh(rb) / rb
    # asinh(y)/y = 1 - y^2/6 + 3 y^4/40 - 5 y^6/112 + ...; y^8 < 1e-16 here
    ser = 1.0 + b * (-1.0 / 6.0 + b * (3.0 / 40.0 + b * (-5.0 / 112.0)))
    return np.where(small, ser, out)


def _closed(a, k):
    """The closed forms (module docstring) for k > 0; a k <= B_QUAD is not required."""
    c = 1.0 - a
    b = a * k
    opb = 1.0 + b
    r = 1.0 / np.sqrt(opb)
    A = _asinh_ratio(b)
    J1 = 0.5 * (np.sqrt(opb) + A)
    z = c * k / opb
    small = np.abs(z) < 1e-3
    zs = np.where(small, 1.0, z)
    pos = zs > 0
    root = np.sqrt(np.abs(zs))
    with np.errstate(invalid="ignore", divide="ignore"):
        F_pos = np.arctan(root) / root
        # artanh(y) = asinh(y / sqrt(1 - y^2)), y^2 = -z, 1 - y^2 = (1 + k)/(1 + a k)
        F_neg = np.arcsinh(np.sqrt(np.maximum(-c, 0.0) * k / (1.0 + k))) / root
    ser = 1.0 + z * (-1.0 / 3 + z * (1.0 / 5 + z * (-1.0 / 7 + z * (1.0 / 9 + z * (-1.0 / 11)))))
    F = np.where(small, ser, np.where(pos, F_pos, F_neg))
    I1 = a * A + c * r * F
    # a > 1: sqrt(k) I1 = sqrt(a) artanh(X) - sqrt(a-1) artanh(Y) with X = sqrt(a) S,
    # Y = sqrt(a-1) S; artanh X - artanh Y = artanh((X - Y)/(1 - X Y)) has no cancellation.
    big = a > 1.0
    if np.any(big):
        ab = np.where(big, a, 2.0)
        kb = np.broadcast_to(k, np.shape(ab))
        sq_a, sq_c = np.sqrt(ab), np.sqrt(ab - 1.0)
        sigma = sq_a + sq_c
        D = np.arcsinh(np.sqrt(kb * (1.0 + ab * kb)) / np.sqrt(sigma**2 + kb * (2.0 * sigma * sq_a - 1.0)))
        I1_big = (sq_c * D + np.arcsinh(np.sqrt(ab * kb)) / sigma) / np.sqrt(kb)
        I1 = np.where(big, I1_big, I1)
    Q2T = r * (opb / (2.0 * (1.0 + k)) + 0.5 * F)  # int_0^1 sqrt(w)/u^2 dx
    I2 = a * I1 + c * Q2T
    I3 = (J1 - I1) / k
    I4 = a * I3 + c * (I1 - Q2T) / k
    return J1, I1, I2, I3, I4


def _gauss_x(a, k):
    """Gauss-Legendre in x on [-1, 1] (integrands even): for max(k, a k) small."""
    a = a[..., None]
    k = k[..., None]
    x2 = _XG**2
    u = 1.0 + k * x2
    sw = np.sqrt(1.0 + a * k * x2)
    w = 0.5 * _WG
    f1 = sw / u
    f2 = sw * (1.0 + a * k * x2) / (u * u)
    return ((sw * w).sum(-1), (f1 * w).sum(-1), (f2 * w).sum(-1),
            (x2 * f1 * w).sum(-1), (x2 * f2 * w).sum(-1))


def _gauss_theta(a, k):
    """Composite Gauss-Legendre in theta, x = sinh(theta)/sqrt(a k): for a > 1."""
    a = a[..., None, None]
    k = k[..., None, None]
    b = a * k
    H = np.arcsinh(np.sqrt(b))
    h = H / N_PANELS
    theta = h * (np.arange(N_PANELS)[:, None] + 0.5 * (_TG + 1.0))
    wt = 0.5 * h * _TW / np.sqrt(b)  # d theta weights times dx/dtheta / cosh(theta)
    sh = np.sinh(theta)
    ch2 = 1.0 + sh * sh  # cosh^2 = w
    x2 = sh * sh / b
    u = 1.0 + sh * sh / a  # 1 + k x^2
    f0 = ch2 * wt  # sqrt(w) * (dx/dtheta = cosh/sqrt(b))
    f1 = f0 / u
    f2 = f1 * ch2 / u
    s = lambda f: f.sum(axis=(-1, -2))  # noqa: E731
    return s(f0), s(f1), s(f2), s(x2 * f1), s(x2 * f2)


def integrals(a, k) -> Integrals:
    """J1 and I1..I4 of eqs (14)-(15) at (a, k), vectorised and accurate to ~1e-14.

    Parameters
    ----------
    a : array_like
        The paper's a of eq (16) (dimensionless), a >= 0.
    k : array_like
        The paper's k = L^2 / (4 I (1/m + 1/M)) (dimensionless), k >= 0.

    Returns
    -------
    Integrals
        Arrays of the broadcast shape of ``a`` and ``k`` (0-d arrays for scalars).

    Notes
    -----
    Closed forms and branches are derived in the module docstring. The relative error
    against adaptive quadrature is below 1e-13 over a in [1e-3, 1e3], k in {0} U
    [1e-12, 1e7] (see ``tests/test_theory_integrals.py``).
    """
    a, k = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(k, dtype=float))
    if np.any(~np.isfinite(a)) or np.any(~np.isfinite(k)) or np.any(a < 0) or np.any(k < 0):
        from needlebath.scene import InputError
        raise InputError("integrals need finite a >= 0 and k >= 0")
    shape = a.shape
    a = a.ravel()
    k = k.ravel()
    out = np.empty((5, a.size))
    zero = k == 0.0
    out[:, zero] = np.array([1.0, 1.0, 1.0, 1.0 / 3.0, 1.0 / 3.0])[:, None]
    b = a * k
    gx = ~zero & (((a <= 1.0) & (k <= K_SMALL)) | ((a > 1.0) & (b <= 0.1)))
    gt = ~zero & (a > 1.0) & (b > 0.1) & (b <= B_QUAD)
    cl = ~zero & ~gx & ~gt
    if gx.any():
        out[:, gx] = np.array(_gauss_x(a[gx], k[gx]))
    if gt.any():
        out[:, gt] = np.array(_gauss_theta(a[gt], k[gt]))
    if cl.any():
        out[:, cl] = np.array(_closed(a[cl], k[cl]))
    return Integrals(*(v.reshape(shape) for v in out))
