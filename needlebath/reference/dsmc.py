"""Plain-Python reference of the DSMC of one needle (slow; for tests only).

Written from docs/physics.md ("DSMC of the homogeneous Boltzmann equation") independently of
:mod:`needlebath.dsmc.contact`: numpy's random Generator (not the kernel's xoshiro, ziggurat or
sincos), the simplest exact bound and plain rejection. The kernel is held to it
statistically (``tests/test_dsmc_reference.py``), never step by step.

The collisions form a Poisson process in (t, lambda, Y) with intensity
n |g| phi(Y) dt dlambda dY (L = 1), where lambda is uniform on the needle, Y is the bath
point's normal velocity, phi = N(0, T/m), and g = v.u_perp(theta(t)) + lambda omega - Y
the relative normal velocity. With the constant B = |v| + |omega| L/2 (>= |v.u_perp +
lambda omega| during the whole free flight), |g| <= B + |Y|, so the process is a thinning
of the process of intensity n (B + |Y|) phi(Y): candidates at the constant rate
n L (B + E|Y|), E|Y| = sqrt(2T/(pi m)), Y from the density (B + |Y|) phi(Y) / (B + E|Y|)
(a Gaussian with weight B, a two-sided Rayleigh with weight E|Y|), accepted with
probability |g| / (B + |Y|) at the needle's orientation at the candidate's time.

``rate="frozen"`` is the paper's approximation (kept as a variant in the DSMC): the
waiting time is drawn from the collision rate at the start of the flight
(n int E|w(lambda) - Y| dlambda, by quadrature), the needle is turned by omega t, and the
contact is drawn from the density |g| phi(Y) at the new orientation (same rejection,
without advancing time).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from needlebath.scene import M

__all__ = ["collision", "simulate", "flux_integral"]


@functools.lru_cache(maxsize=1024)  # a pure function of floats; the tests reuse start states
def flux_integral(w0, omega, sd, length=1.0):
    """int over the needle of E|w0 + lambda omega - Y|, Y ~ N(0, sd^2), by adaptive quadrature
    of h(w) = w erf(w/(sd sqrt 2)) + 2 sd phi(w/sd)."""
    from scipy.integrate import quad

    def h(lam):
        w = w0 + lam * omega
        z = w / sd
        return w * math.erf(z / math.sqrt(2.0)) + 2.0 * sd * math.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)

    return quad(h, -0.5 * length, 0.5 * length, epsabs=0.0, epsrel=1e-13, limit=200)[0]


def _contact(rng, B, sd, mean_abs_y):
    """(lambda, Y) of a candidate: lambda uniform on the needle, Y ~ (B + |Y|) phi(Y)."""
    lam = rng.uniform(-0.5, 0.5)
    if rng.uniform() * (B + mean_abs_y) < B:
        y = rng.normal(0.0, sd)
    else:  # |Y| phi(Y) / E|Y|: a Rayleigh magnitude with a random sign
        y = sd * math.sqrt(2.0 * rng.exponential()) * (1.0 if rng.uniform() < 0.5 else -1.0)
    return lam, y


def collision(rng, scene, vx, vy, omega, theta, rate="exact"):
    """One free flight and the collision that ends it.

    Parameters
    ----------
    rng : numpy.random.Generator
    scene : Scene
    vx, vy, omega, theta : float
        Needle state at the start of the flight (M = L = 1).
    rate : {"exact", "frozen"}

    Returns
    -------
    dict with ``flight`` (duration), ``vx``, ``vy``, ``omega``, ``theta`` after the
    collision, ``lam``, ``g`` (relative normal velocity before it) and ``candidates``.
    """
    n, m, inertia, alpha = scene.density, scene.mass_ratio, scene.inertia, scene.restitution
    sd = math.sqrt(scene.temperature / m)
    mean_abs_y = sd * math.sqrt(2.0 / math.pi)
    B = math.hypot(vx, vy) + 0.5 * abs(omega)
    candidates = 0
    if rate == "exact":
        t = 0.0
        while True:
            candidates += 1
            t += rng.exponential() / (n * (B + mean_abs_y))
            th = theta + omega * t
            lam, y = _contact(rng, B, sd, mean_abs_y)
            g = -vx * math.sin(th) + vy * math.cos(th) + lam * omega - y
            if rng.uniform() * (B + abs(y)) < abs(g):
                break
    elif rate == "frozen":
        w0 = -vx * math.sin(theta) + vy * math.cos(theta)
        t = rng.exponential() / (n * flux_integral(w0, omega, sd))
        th = theta + omega * t
        while True:
            candidates += 1
            lam, y = _contact(rng, B, sd, mean_abs_y)
            g = -vx * math.sin(th) + vy * math.cos(th) + lam * omega - y
            if rng.uniform() * (B + abs(y)) < abs(g):
                break
    else:
        raise ValueError(f"rate must be 'exact' or 'frozen', got {rate!r}")
    # docs/physics.md "Collision rule": normal impulse J along u_perp at lambda
    J = -(1.0 + alpha) * g / (1.0 / m + 1.0 / M + lam * lam / inertia)
    return {"flight": t, "vx": vx - J * math.sin(th) / M, "vy": vy + J * math.cos(th) / M,
            "omega": omega + lam * J / inertia, "theta": th, "lam": lam, "g": g,
            "candidates": candidates}


def simulate(scene, collisions, seed, vx, vy, omega, theta, *, rate="exact"):
    """``collisions`` successive collisions of one needle from the given state.

    Parameters
    ----------
    scene : Scene
        The scene (density n L^2, mass ratio m/M, inertia I in M L^2, restitution, bath
        temperature T).
    collisions : int
        Number of collisions.
    seed : int or numpy.random.SeedSequence
        Seed of numpy's generator (:func:`numpy.random.default_rng`).
    vx, vy : float
        The needle's velocity at the start, in sqrt(T/M).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    theta : float
        Its angle (rad).
    rate : {"exact", "frozen"}
        The exact thinning, or the paper's frozen rate (module doc).

    Returns
    -------
    dict
        The time integrals ``sum_et``, ``sum_er`` of E_T = M v^2/2 and E_R = I omega^2/2
        over the free flights, the total ``time`` (in L sqrt(M/T)), ``candidates`` and the
        final state ``state`` = (vx, vy, omega, theta).
    """
    rng = np.random.default_rng(seed)
    out = {"sum_et": 0.0, "sum_er": 0.0, "time": 0.0, "candidates": 0}
    for _ in range(collisions):
        c = collision(rng, scene, vx, vy, omega, theta, rate)
        out["sum_et"] += 0.5 * M * (vx * vx + vy * vy) * c["flight"]
        out["sum_er"] += 0.5 * scene.inertia * omega * omega * c["flight"]
        out["time"] += c["flight"]
        out["candidates"] += c["candidates"]
        vx, vy, omega, theta = c["vx"], c["vy"], c["omega"], c["theta"]
    out["state"] = (vx, vy, omega, theta)
    return out
