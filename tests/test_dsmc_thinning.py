"""The thinning kernel against the exact hazard of the time-dependent collision rate.

Independent of the kernel's algorithm: from a fixed state (v, omega, theta), the first
collision time of the exact Boltzmann dynamics has survival S(t) = exp(-n int_0^t F(s) ds)
with F(s) = int dlambda E|w(s, lambda) - Y|, w = v.u_perp(theta + omega s) + lambda omega,
Y ~ N(0, T/m), computed here by scipy quadrature; and (t, lambda, Y) of the collision has
density S(t) n |w - Y| phi(Y). The kernel's flights are compared with it by a KS test
(fixed seed, significance 1e-3) and its E[lambda^2], E[lambda Y] with the double
quadrature (k = 4 error bars). The frozen-rate approximation must fail the same KS test
(the test can fail).
"""

import math

import numba
import numpy as np
import pytest
from scipy import integrate, stats

from needlebath.dsmc import contact as K
from needlebath._rng import seed_states


@numba.njit
def _flights(count, vx, vy, om, th, n, sd, rng, frozen):
    out = np.empty((count, 3))
    may = sd * math.sqrt(2 / math.pi)
    for i in range(count):
        if frozen:
            f, _, lam, y, _, _, _, _ = K._propose_frozen(vx, vy, om, th, n, sd, may, rng)
        else:
            f, _, lam, y, _, _, _, _ = K._propose_exact(vx, vy, om, th, n, sd, may, rng)
        out[i, 0] = f
        out[i, 1] = lam
        out[i, 2] = y
    return out


def _h(w, sd):  # E|w - Y|, Y ~ N(0, sd^2)
    z = w / sd
    return w * math.erf(z / math.sqrt(2)) + 2 * sd * math.exp(-0.5 * z * z) / math.sqrt(2 * math.pi)


def _hazard(theta, vx, vy, om, sd):
    w0 = -vx * math.sin(theta) + vy * math.cos(theta)
    return integrate.quad(lambda lam: _h(w0 + lam * om, sd), -0.5, 0.5, epsabs=1e-13)[0]


def _exact(state, tmax, points=1201):
    vx, vy, om, th, n, sd = state
    grid = np.linspace(0.0, tmax, points)
    haz = np.array([n * _hazard(th + om * t, vx, vy, om, sd) for t in grid])
    cum = integrate.cumulative_trapezoid(haz, grid, initial=0.0)
    return grid, cum


def _moments(state, t):
    """n int dlambda int dY (lambda^2, lambda Y) |w - Y| phi(Y) at time t (grid quadrature)."""
    vx, vy, om, th, n, sd = state
    theta = th + om * t
    w0 = -vx * math.sin(theta) + vy * math.cos(theta)
    ys = np.linspace(-8 * sd, 8 * sd, 801)
    phi = np.exp(-0.5 * (ys / sd) ** 2) / (sd * math.sqrt(2 * math.pi))
    ls = np.linspace(-0.5, 0.5, 401)
    wl = np.ones_like(ls)
    wl[0] = wl[-1] = 0.5
    W = np.abs(w0 + ls[:, None] * om - ys[None, :]) * phi[None, :] * wl[:, None]
    dl, dy = ls[1] - ls[0], ys[1] - ys[0]
    return n * dl * dy * np.array([(W * ls[:, None] ** 2).sum(), (W * ls[:, None] * ys[None, :]).sum()])


# (vx, vy, omega, theta, n, sd): a turning needle, a fast spinner with a slow bath, and a
# fast needle in a cold bath starting edge-on (the rate grows ~20 x as it turns)
STATES = [(0.8, -0.3, 5.0, 0.4, 1.0, 1.0), (2.0, 0.1, -12.0, 1.0, 0.3, 0.4), (3.0, 0.0, 1.0, 0.0, 1.0, 0.2)]


@pytest.mark.parametrize("state", STATES)
def test_first_flight_and_contact_moments_follow_the_exact_hazard(state):
    vx, vy, om, th, n, sd = state
    count = 40_000
    o = _flights(count, vx, vy, om, th, n, sd, seed_states(1, 1)[0].copy(), False)
    tmax = float(o[:, 0].max())
    grid, cum = _exact(state, tmax)
    ks = stats.kstest(o[:, 0], lambda t: 1.0 - np.exp(-np.interp(t, grid, cum)))
    assert ks.pvalue > 1e-3  # significance 1e-3 at a fixed seed
    # E[lambda^2], E[lambda Y] at the collision: int dt S(t) moments(t)
    sub = slice(None, None, 12)
    mm = np.array([_moments(state, t) for t in grid[sub]])
    exact = integrate.trapezoid(np.exp(-cum[sub])[:, None] * mm, grid[sub], axis=0)
    x = np.stack([o[:, 1] ** 2, o[:, 1] * o[:, 2]])
    mc, se = x.mean(1), x.std(1) / math.sqrt(count)
    assert np.all(np.abs(mc - exact) <= 4 * se + 1e-4 * np.abs(exact))  # k = 4 (+ quadrature)


def test_frozen_rate_fails_the_same_test():
    state = STATES[2]
    vx, vy, om, th, n, sd = state
    o = _flights(40_000, vx, vy, om, th, n, sd, seed_states(1, 1)[0].copy(), True)
    grid, cum = _exact(state, float(o[:, 0].max()))
    ks = stats.kstest(o[:, 0], lambda t: 1.0 - np.exp(-np.interp(t, grid, cum)))
    assert ks.pvalue < 1e-6
